// `pbd serve`: the interactive action visualization (paper Sec. III-D) in a browser,
// and with --speech the spoken dialog of Sec. III-B: commands heard on the microphone
// (or read from a WAV / raw stream) go to the same session as the HTTP API, and the
// session's answers are spoken (sound card or a WAV file).
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "commands.h"
#include "pbd/core/action_library.h"
#include "pbd/core/commands.h"
#include "pbd/core/data_dir.h"
#include "pbd/speech/audio.h"
#include "pbd/speech/audio_device.h"
#include "pbd/speech/recognizer.h"
#include "pbd/speech/session_voice.h"
#include "pbd/speech/synthesizer.h"
#include "serve_http.h"
#include "serve_stack.h"

namespace pbd::cli {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

struct ServeOptions {
  std::string db;
  std::string scene = "tabletop";
  bool scene_given = false;
  std::string robot = "sim";
  std::string ros_master;
  std::string cloud_topic;
  double ros_timeout = 5.0;
  int port = 8080;
  std::string bind = "127.0.0.1";
  std::string token;
  std::vector<std::string> allow_hosts;
  std::string gui_dir = dataDir(DataKind::kGui);
  bool json = false;
  bool collision_check = serve::ServeStackOptions{}.collision_check;

  // --speech: listen and speak.
  bool speech = false;
  // Where commands are heard: empty = the ALSA capture device `speech_device`; else a
  // WAV file, or with speech_raw a raw 16 kHz mono s16le stream ("-" = stdin).
  std::string speech_input;
  bool speech_raw = false;
  std::string speech_device = "default";
  // Where answers are spoken: empty = the ALSA playback device `speech_playback`; else a WAV file.
  std::string speech_output;
  std::string speech_playback = "default";
  speech::SynthesizerOptions voice;
  speech::RecognizerOptions recognizer;
  speech::VoiceDialogOptions speech_dialog;
};

// Everything --speech needs, checked before the library is opened or the port bound,
// so a missing model, voice, file or sound card is a refused start with a message
// naming it (and the package), not a silent server.
struct SpeechParts {
  std::unique_ptr<speech::Recognizer> recognizer;
  std::unique_ptr<speech::SpeakerVoice> voice;
};

Status prepareSpeech(const ServeOptions& o, SpeechParts* parts) {
  if (Status s = speech::Recognizer::create(o.recognizer, &parts->recognizer); !s)
    return Status::Error("--speech: " + s.message());
  std::string why;
  if (!o.voice.IsValid(&why)) return Status::Error("--speech: voice: " + why);
  speech::AudioBuffer probe;
  if (Status s = speech::synthesize("ready", o.voice, &probe); !s) return Status::Error("--speech: " + s.message());
  if (o.speech_input.empty()) {
    std::unique_ptr<speech::Microphone> mic;
    if (Status s = speech::Microphone::open(o.speech_device, &mic); !s)
      return Status::Error("--speech: microphone: " + s.message() +
                           "; choose it with --speech-device (ALSA, library package libasound2), or give "
                           "--speech-input FILE.wav");
  } else if (o.speech_raw) {
    if (o.speech_input != "-" && !std::filesystem::is_regular_file(o.speech_input))
      return Status::Error("--speech-input " + o.speech_input + ": no such file");
  } else {
    speech::AudioBuffer audio;  // read once to refuse a bad file before the server starts
    if (Status s = speech::readWav(o.speech_input, &audio); !s) return Status::Error("--speech-input: " + s.message());
  }
  speech::VoiceOutput out;
  out.wav_path = o.speech_output;
  out.device = o.speech_playback;
  if (o.speech_output.empty()) {
    if (Status s = speech::checkPlaybackDevice(o.speech_playback); !s)
      return Status::Error("--speech: sound card: " + s.message() +
                           "; choose it with --speech-playback-device, or give --speech-output FILE.wav");
  } else {
    const std::filesystem::path dir = std::filesystem::absolute(o.speech_output).parent_path();
    if (!std::filesystem::is_directory(dir))
      return Status::Error("--speech-output " + o.speech_output + ": folder " + dir.string() + " does not exist");
  }
  parts->voice = std::make_unique<speech::SpeakerVoice>(o.voice, out);
  return Status::Ok();
}

std::string jsonOutcome(const speech::VoiceEvent& e) {
  const speech::Recognition& r = e.utterance.recognition;
  nlohmann::json j;
  if (e.expired) {
    j = {{"outcome", "question_expired"}};
  } else {
    j = {{"outcome", speech::toString(r.outcome)},
         {"start_s", e.utterance.start_seconds},
         {"end_s", e.utterance.end_seconds},
         {"hypothesis", r.hypothesis}};
    j["command"] = r.command ? nlohmann::json(std::string(commandInfo(*r.command).id)) : nlohmann::json(nullptr);
    j["answer"] = r.answer ? nlohmann::json(toString(*r.answer)) : nlohmann::json(nullptr);
  }
  // What the session did: "done", "no_change", "refused", or "asked" (the sentence is the question).
  j["response"] = e.response ? nlohmann::json(toString(e.response->outcome)) : nlohmann::json(nullptr);
  j["sentence"] = e.response ? nlohmann::json(e.response->sentence) : nlohmann::json(nullptr);
  return nlohmann::json{{"speech", j}}.dump();
}

// Feeds the chosen input to a VoiceSessionDriver over the server's session until the
// input ends (a file) or `stop` (the microphone), reporting every utterance.
void runSpeech(const ServeOptions& o, SpeechParts& parts, Session& session, const std::atomic<bool>& stop) {
  speech::SessionDialog dialog(session);
  speech::VoiceSessionDriver driver(dialog, *parts.recognizer, o.speech_dialog, [&o](const speech::VoiceEvent& e) {
    if (o.json) {
      std::cout << jsonOutcome(e) << std::endl;
      return;
    }
    const auto& r = e.utterance.recognition;
    if (e.expired)
      std::cerr << "pbd serve: no answer to the question -> \"" << e.response->sentence << "\"\n";
    else if (e.response)
      std::cerr << "pbd serve: heard "
                << (r.answer ? std::string(r.answer == Answer::kYes ? "YES" : "NO")
                             : std::string(commandInfo(*r.command).phrase))
                << " -> \"" << e.response->sentence << "\"\n";
    else
      std::cerr << "pbd serve: ignored an utterance (" << speech::toString(r.outcome)
                << (r.hypothesis.empty() ? "" : ", closest command \"" + r.hypothesis + "\"") << ")\n";
  });
  Status status = Status::Ok();
  std::string source;
  if (o.speech_input.empty()) {
    source = "microphone '" + o.speech_device + "'";
    status = driver.listenMicrophone(o.speech_device, stop);
  } else {
    source = o.speech_input;
    status = o.speech_raw ? driver.listenRaw(o.speech_input) : driver.listenWav(o.speech_input);
  }
  parts.voice->flush();
  if (!status.ok()) {
    std::cerr << "pbd serve: speech input stopped: " << status.message() << "\n";
  } else if (!o.json) {
    std::cerr << "pbd serve: speech input " << source << " ended: " << driver.utterances() << " utterance(s), "
              << driver.commands() << " command(s)\n";
  }
  if (const std::string e = parts.voice->lastError(); !e.empty())
    std::cerr << "pbd serve: speaking failed: " << e << "\n";
}

void runServe(const ServeOptions& o) {
  serve::HttpServerOptions ho;
  ho.bind = o.bind;
  ho.port = o.port;
  ho.token = o.token;
  ho.allowed_hosts = o.allow_hosts;
  ho.gui_dir = o.gui_dir;
  // Checked before anything opens the library: a refused start leaves no file behind.
  std::string why;
  if (!ho.IsValid(&why)) throw std::runtime_error(why);
  const std::string three = o.gui_dir + "/vendor/three/three.module.js";
  if (!std::filesystem::exists(three))
    throw std::runtime_error("the GUI in " + o.gui_dir + " is not built (" + three +
                             " is missing): run scripts/build-gui.sh");
  if (o.robot == "ros" && o.scene_given)
    throw std::runtime_error("--scene is for the simulated robot; --robot ros sees the real table");
  if (o.robot == "sim" && (!o.ros_master.empty() || !o.cloud_topic.empty()))
    throw std::runtime_error("--ros-master and --cloud-topic need --robot ros");
  SpeechParts speech_parts;
  if (o.speech) {
    if (Status s = prepareSpeech(o, &speech_parts); !s) throw std::runtime_error(s.message());
  }
  serve::ServeStackOptions so;
  so.library_path = o.db.empty() ? defaultLibraryPath() : o.db;
  so.scene = o.scene;
  so.robot = o.robot;
  so.ros_master = o.ros_master;
  so.ros_cloud_topic = o.cloud_topic;
  so.ros_connect_timeout = o.ros_timeout;
  so.voice = speech_parts.voice.get();
  so.microphone = o.speech;
  so.collision_check = o.collision_check;
  std::unique_ptr<serve::ServeStack> stack;
  if (Status s = serve::ServeStack::create(so, &stack); !s) throw std::runtime_error(s.message());
  serve::HttpServer server(stack->api(), ho);
  if (Status s = server.start(); !s) throw std::runtime_error(s.message());
  // After the start: a start refused for its input says only why.
  warnIfUnchecked(o.collision_check);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const std::string host = o.bind.find(':') != std::string::npos ? "[" + o.bind + "]" : o.bind;
  const std::string url = "http://" + host + ":" + std::to_string(server.port()) + "/";
  if (o.json) {
    // One line for scripts that start the server and need its address.
    nlohmann::json line = {{"url", url}, {"port", server.port()}, {"library", so.library_path}, {"robot", stack->robotKind()},
                           {"scene", stack->sceneName()},
                           {"scene_file", stack->scenePath()},
                           {"gui_dir", o.gui_dir}};
    if (o.speech)
      line["speech"] = {{"input", o.speech_input.empty() ? "alsa:" + o.speech_device : o.speech_input},
                        {"output", o.speech_output.empty() ? "alsa:" + o.speech_playback : o.speech_output}};
    std::cout << line.dump() << std::endl;
  } else {
    std::cout << "pbd serve: listening on " << url << (o.token.empty() ? "" : "?token=<token>") << "\n"
              << "  library " << so.library_path
              << (stack->robotKind() == "ros" ? std::string(", the PR2 over ROS")
                                              : ", scene '" + stack->sceneName() + "' (" + stack->scenePath() + ")")
              << ", GUI " << o.gui_dir << "\n";
    if (o.speech)
      std::cout << "  speech: listening to "
                << (o.speech_input.empty() ? "ALSA device '" + o.speech_device + "'" : o.speech_input)
                << ", speaking to "
                << (o.speech_output.empty() ? "ALSA device '" + o.speech_playback + "'" : o.speech_output) << "\n";
    std::cout << "  Ctrl-C stops." << std::endl;
  }
  // Spoken commands on a thread of their own, into the API's session (its lock makes
  // that safe alongside HTTP requests); the listener's state is this thread's alone.
  std::thread speech_thread;
  if (o.speech) speech_thread = std::thread([&] { runSpeech(o, speech_parts, stack->session(), g_stop); });
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (!o.json) std::cout << "pbd serve: stopping" << std::endl;
  // A file being read is read to its end (its commands are not cut off half-way).
  if (speech_thread.joinable()) speech_thread.join();
  server.stop();
}

}  // namespace

void registerServeCommand(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  auto* cmd = app.add_subcommand("serve",
                                 "Serve the browser GUI and the JSON API: program the simulated PR2 (or, with --robot "
                                 "ros, the real one) by demonstration and edit the learned actions (open the printed "
                                 "address)");
  cmd->add_option("--db", o->db,
                  "Action library file (created when missing). Default: $PBD_LIBRARY, else "
                  "$XDG_DATA_HOME/pbd/actions.db, else ~/.local/share/pbd/actions.db");
  cmd->add_option("--scene", o->scene,
                  "World to simulate: a scene file (datasets/scenes/*.json schema) or 'tabletop' (the shipped "
                  "datasets/scenes/tabletop.json: snack box, cup, plate)")
      ->capture_default_str()
      ->each([o](const std::string&) { o->scene_given = true; });
  cmd->add_option("--robot", o->robot,
                  "sim: the simulated PR2 and world; ros: the PR2 over ROS 1 (README \"Running on a PR2\")")
      ->capture_default_str()
      ->check(CLI::IsMember({"sim", "ros"}));
  cmd->add_option("--ros-master", o->ros_master, "--robot ros: the ROS master URI (default $ROS_MASTER_URI)");
  cmd->add_option("--cloud-topic", o->cloud_topic,
                  "--robot ros: the head Kinect's PointCloud2 topic (default /head_mount_kinect/depth_registered/points)");
  cmd->add_option("--ros-timeout", o->ros_timeout,
                  "--robot ros: seconds to wait for the master and each of the robot's topics, actions and services")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  addCollisionCheckFlag(cmd, &o->collision_check);
  cmd->add_option("--port", o->port, "TCP port (0 picks a free one)")->capture_default_str()->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", o->bind, "Address to listen on; anything but loopback needs --token")->capture_default_str();
  cmd->add_option("--token", o->token, "Secret every API request must carry (Bearer header or ?token=)");
  cmd->add_option("--allow-host", o->allow_hosts,
                  "A name (or address) browsers may reach this server by, besides localhost, loopback and the "
                  "--bind address (repeatable; e.g. the robot's DNS name). Requests naming any other Host are "
                  "refused (DNS rebinding)");
  cmd->add_option("--gui-dir", o->gui_dir, "Folder of the GUI's files")->capture_default_str();
  cmd->add_flag("--json", o->json,
                "Print the address as one JSON line ({\"url\", \"port\", ...}) instead of text (with --speech, "
                "then one {\"speech\": ...} line per utterance heard)");
  cmd->add_flag("--speech", o->speech,
                "Listen for spoken commands (Pocketsphinx, package pocketsphinx-en-us) and speak the answers "
                "(eSpeak NG, package espeak-ng-data); they drive the same session as the API");
  cmd->add_option("--speech-input", o->speech_input,
                  "With --speech: hear commands from this WAV file (any PCM rate, resampled) instead of the "
                  "microphone; with --speech-raw a raw 16 kHz mono s16le stream ('-' = stdin)");
  cmd->add_flag("--speech-raw", o->speech_raw, "--speech-input is a raw 16 kHz mono 16-bit little-endian stream");
  cmd->add_option("--speech-device", o->speech_device, "ALSA capture device (microphone) for --speech")
      ->capture_default_str();
  cmd->add_option("--speech-output", o->speech_output,
                  "With --speech: write the spoken answers to this WAV file (16 kHz mono) instead of the sound card");
  cmd->add_option("--speech-playback-device", o->speech_playback, "ALSA playback device for the spoken answers")
      ->capture_default_str();
  cmd->add_option("--voice", o->voice.voice, "eSpeak NG voice of the answers (en-us, en-gb, en-us+f3, ...)")
      ->capture_default_str();
  cmd->add_option("--rate", o->voice.rate_wpm, "Speaking rate of the answers, words per minute (80..450)")
      ->capture_default_str();
  cmd->add_option("--speech-model", o->recognizer.acoustic_model, "Pocketsphinx acoustic model directory")
      ->capture_default_str();
  cmd->add_option("--speech-dict", o->recognizer.dictionary, "Pocketsphinx pronunciation dictionary")
      ->capture_default_str();
  cmd->add_option("--answer-timeout", o->speech_dialog.answer_timeout_seconds,
                  "With --speech: seconds after \"Did you say ...?\" within which YES or NO must begin (then the "
                  "spoken command is cancelled)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->callback([o] { runServe(*o); });
}

}  // namespace pbd::cli
