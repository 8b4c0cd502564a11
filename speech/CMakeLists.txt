# pbd::speech -- spoken commands (Pocketsphinx) and spoken answers (eSpeak NG).
# May use: core (public); pocketsphinx, sphinxbase, espeak-ng, ALSA (private, pkg-config).
find_package(PkgConfig REQUIRED)
# Debian 12's sphinxbase.pc lists -I/usr/include/sphinxbase, which does not exist (the
# headers are in /usr/include/x86_64-linux-gnu/sphinxbase): an IMPORTED_TARGET would
# fail at generate time, so the include directories are filtered by hand.
pkg_check_modules(POCKETSPHINX REQUIRED pocketsphinx sphinxbase)
set(PBD_SPHINX_INCLUDE_DIRS "")
foreach(dir IN LISTS POCKETSPHINX_INCLUDE_DIRS)
  if(IS_DIRECTORY "${dir}")
    list(APPEND PBD_SPHINX_INCLUDE_DIRS "${dir}")
  endif()
endforeach()
pkg_check_modules(ESPEAKNG REQUIRED IMPORTED_TARGET espeak-ng)
pkg_check_modules(ALSA REQUIRED IMPORTED_TARGET alsa)
find_package(Threads REQUIRED)

add_library(pbd_speech
  src/audio.cpp
  src/audio_device.cpp
  src/grammar.cpp
  src/recognizer.cpp
  src/listener.cpp
  src/synthesizer.cpp
  src/session_voice.cpp
)
add_library(pbd::speech ALIAS pbd_speech)
target_include_directories(pbd_speech PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(pbd_speech SYSTEM PRIVATE ${PBD_SPHINX_INCLUDE_DIRS})
target_link_libraries(pbd_speech
  PUBLIC pbd::core
  PRIVATE ${POCKETSPHINX_LINK_LIBRARIES} PkgConfig::ESPEAKNG PkgConfig::ALSA Threads::Threads pbd_warnings)

# Installed as pbd::speech (cmake/PbdInstall.cmake).
pbd_install_library(pbd_speech)
