// libFuzzer harness: WAV files (speech/audio.h readWav and the resampling readWavForRecognition).
#include "fuzz_input.h"
#include "pbd/speech/audio.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = pbd::fuzz::inputFile(data, size, ".wav");
  pbd::speech::AudioBuffer audio;
  if (pbd::speech::readWav(path, &audio).ok()) (void)pbd::speech::readWavForRecognition(path, &audio);
  return 0;
}
