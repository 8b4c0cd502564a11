# GoogleTest suite, one executable per module, registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

# Small shared helpers: SE(3) near-equality, error-message matchers, temp dirs.
add_library(pbd_test_util STATIC
  util/test_util.cpp
)
target_include_directories(pbd_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_test_util PUBLIC pbd::core GTest::gtest GTest::gmock PRIVATE pbd_warnings)
target_compile_definitions(pbd_test_util PUBLIC
  PBD_SHARED_DATA_DIR="${PBD_SHARED_DATA_DIR}"
  PBD_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PBD_BINARY_DIR="${CMAKE_BINARY_DIR}")

# pbd_add_test(<name> SOURCES ... LIBS ...): one gtest executable, tests discovered by ctest.
function(pbd_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE pbd_test_util GTest::gtest_main ${T_LIBS} pbd_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

pbd_add_test(core_tests SOURCES
  core/se3_test.cpp
  core/frame_assignment_test.cpp
  core/frame_warnings_test.cpp
  core/edits_test.cpp
  core/history_test.cpp
  core/session_test.cpp
  core/data_dir_test.cpp
  core/statistics_test.cpp
  core/confirmation_test.cpp
  core/landmark_naming_test.cpp
  core/refusal_test.cpp
  core/free_dimensions_test.cpp
  core/mirror_test.cpp
  core/motion_test.cpp
  core/contact_intent_test.cpp
)

pbd_add_test(execution_tests SOURCES
  execution/trajectory_test.cpp
  execution/keyframe_executor_test.cpp
  execution/icp_refiner_test.cpp
  execution/refinement_reuse_test.cpp
  execution/landmark_symmetry_test.cpp
  execution/repeat_test.cpp
  execution/path_traps_test.cpp
  LIBS pbd::execution pbd::sim pbd::planning pbd::perception
)

set(PBD_PLANNING_TEST_SOURCES
  planning/robot_model_test.cpp
  planning/kinematics_test.cpp
  planning/ik_test.cpp
  planning/relaxed_ik_test.cpp
)
if(PBD_WITH_COLLISION)
  list(APPEND PBD_PLANNING_TEST_SOURCES planning/collision_test.cpp planning/path_check_test.cpp)
endif()
pbd_add_test(planning_tests SOURCES ${PBD_PLANNING_TEST_SOURCES} LIBS pbd::planning)

# The action library, JSON exchange and their crash test.
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
add_library(pbd_library_test_support STATIC core/library_test_support.cpp)
target_include_directories(pbd_library_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_library_test_support PUBLIC pbd::core PRIVATE pbd_warnings)

# The writer child process the crash test kills (a plain program: no GoogleTest).
add_executable(pbd_library_writer core/library_writer_main.cpp)
target_link_libraries(pbd_library_writer PRIVATE pbd_library_test_support pbd_warnings)

pbd_add_test(library_tests
  SOURCES core/action_library_test.cpp core/json_exchange_test.cpp core/library_crash_test.cpp
  LIBS pbd_library_test_support SQLite::SQLite3)
target_compile_definitions(library_tests PRIVATE PBD_LIBRARY_WRITER_PATH="$<TARGET_FILE:pbd_library_writer>")
add_dependencies(library_tests pbd_library_writer)

# The real `pbd` binary, run as a user would.
pbd_add_test(cli_tests SOURCES apps/cli_test.cpp LIBS pbd_library_test_support nlohmann_json::nlohmann_json)
target_compile_definitions(cli_tests PRIVATE PBD_CLI_PATH="$<TARGET_FILE:pbd>")
add_dependencies(cli_tests pbd)

set(PBD_SIM_TEST_SOURCES
  sim/sim_robot_test.cpp
  sim/depth_camera_test.cpp
  sim/world_test.cpp
  sim/sim_world_test.cpp
  sim/kinect_artifacts_test.cpp
  sim/clutter_test.cpp
)
if(PBD_WITH_MUJOCO)
  list(APPEND PBD_SIM_TEST_SOURCES sim/mujoco_world_test.cpp)
endif()
pbd_add_test(sim_tests SOURCES ${PBD_SIM_TEST_SOURCES} LIBS pbd::sim pbd::planning)
if(PBD_WITH_MUJOCO)
  # The MuJoCo model builder alone (sim/src/mujoco_world/model.h, private to pbd::sim), its
  # text compiled by MuJoCo.
  find_package(mujoco 2.2 REQUIRED)
  pbd_add_test(mujoco_model_tests SOURCES sim/mujoco_model_test.cpp LIBS pbd::sim mujoco::mujoco)
  target_include_directories(mujoco_model_tests PRIVATE ${CMAKE_SOURCE_DIR}/sim/src)
endif()

pbd_add_test(registration_tests SOURCES
  registration/similarity_test.cpp
  registration/assignment_test.cpp
  registration/matcher_test.cpp
  registration/scene_generator_test.cpp
  LIBS pbd::registration
)
if(TARGET pbd::bench_registration)
  find_package(nlohmann_json 3.10 REQUIRED)
  pbd_add_test(registration_bench_tests SOURCES
    registration/bench_test.cpp
    LIBS pbd::bench_registration nlohmann_json::nlohmann_json
  )
endif()

# `pbd bench pipeline`: every stage measured, the stages within the total (a 2-repetition run).
if(TARGET pbd_bench_pipeline)
  pbd_add_test(pipeline_bench_tests SOURCES bench/pipeline_bench_test.cpp LIBS pbd_bench_pipeline nlohmann_json::nlohmann_json)
  add_test(NAME cli.bench.pipeline.bad_reps COMMAND pbd bench pipeline --reps 0)
  set_tests_properties(cli.bench.pipeline.bad_reps PROPERTIES PASS_REGULAR_EXPRESSION "--reps")
endif()
# `pbd bench ik`: the tolerance both solvers are held to.
if(TARGET pbd_bench_ik)
  pbd_add_test(ik_bench_tests SOURCES bench/ik_bench_test.cpp LIBS pbd_bench_ik pbd::planning nlohmann_json::nlohmann_json)
endif()

# Marker landmarks (AprilTag) and the simulated tag camera.
pbd_add_test(markers_tests SOURCES
  perception/markers_test.cpp
  LIBS pbd::perception pbd::sim
)
# The marker commands end to end on a small generated set; bad input gives a message
# naming the input and the reason.
set(PBD_MARKERS_SET ${CMAKE_CURRENT_BINARY_DIR}/markers_cli_set)
set(PBD_MARKERS_FIX ${CMAKE_CURRENT_SOURCE_DIR}/perception/fixtures)
add_test(NAME cli.dataset_markers COMMAND pbd dataset markers --seed 3 --views 2 ${PBD_MARKERS_SET})
set_tests_properties(cli.dataset_markers PROPERTIES FIXTURES_SETUP markers_cli_set)
function(pbd_markers_cli_test name regex)
  add_test(NAME cli.${name} COMMAND pbd ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES FIXTURES_REQUIRED markers_cli_set PASS_REGULAR_EXPRESSION "${regex}")
endfunction()
pbd_markers_cli_test(perceive_markers.ok "1 marker landmark"
  perceive --image ${PBD_MARKERS_SET}/frame_0000_grey.png --depth ${PBD_MARKERS_SET}/frame_0000_depth.png
  --intrinsics ${PBD_MARKERS_SET}/intrinsics.json)
pbd_markers_cli_test(perceive_markers.json "\"type\": \"marker\""
  perceive --json --camera-pose 0,0,1,0,0,0 --image ${PBD_MARKERS_SET}/frame_0001_grey.png
  --intrinsics ${PBD_MARKERS_SET}/intrinsics.json)
pbd_markers_cli_test(perceive_markers.unreadable_image "error: image '.*no_such.png': no such file"
  perceive --image ${PBD_MARKERS_SET}/no_such.png --intrinsics ${PBD_MARKERS_SET}/intrinsics.json)
pbd_markers_cli_test(perceive_markers.image_not_an_image "error: image '.*truth.json': cannot be decoded"
  perceive --image ${PBD_MARKERS_SET}/truth.json --intrinsics ${PBD_MARKERS_SET}/intrinsics.json)
pbd_markers_cli_test(perceive_markers.wrong_intrinsics_file "error: intrinsics file '.*truth.json': missing"
  perceive --image ${PBD_MARKERS_SET}/frame_0000_grey.png --intrinsics ${PBD_MARKERS_SET}/truth.json)
pbd_markers_cli_test(perceive_markers.missing_intrinsics_file "error: .*no_such_intrinsics.json"
  perceive --image ${PBD_MARKERS_SET}/frame_0000_grey.png --intrinsics ${PBD_MARKERS_SET}/no_such_intrinsics.json)
pbd_markers_cli_test(perceive_markers.needs_intrinsics "error: --image needs --intrinsics FILE"
  perceive --image ${PBD_MARKERS_SET}/frame_0000_grey.png)
pbd_markers_cli_test(perceive_markers.intrinsics_size "is 640x480 but intrinsics '.*' are for 320x240"
  perceive --image ${PBD_MARKERS_SET}/frame_0000_grey.png --intrinsics ${PBD_MARKERS_FIX}/intrinsics_320x240.json)
pbd_markers_cli_test(perceive_markers.depth_size "is 640x480 but depth '.*depth_4x3_1m.png' is 4x3"
  perceive --image ${PBD_MARKERS_SET}/frame_0000_grey.png --depth ${PBD_MARKERS_FIX}/depth_4x3_1m.png
  --intrinsics ${PBD_MARKERS_SET}/intrinsics.json)
# Tags on boxes standing on a table: the same frame gives object and marker landmarks.
set(PBD_MARKERS_OBJECT_SET ${CMAKE_CURRENT_BINARY_DIR}/markers_cli_object_set)
add_test(NAME cli.dataset_markers_object
  COMMAND pbd dataset markers --seed 4 --views 1 --placement object --max-distance 1.0 ${PBD_MARKERS_OBJECT_SET})
set_tests_properties(cli.dataset_markers_object PROPERTIES FIXTURES_SETUP markers_cli_object_set)
add_test(NAME cli.perceive_markers.objects_and_markers
  COMMAND pbd perceive --image ${PBD_MARKERS_OBJECT_SET}/frame_0000_grey.png
  --depth ${PBD_MARKERS_OBJECT_SET}/frame_0000_depth.png --intrinsics ${PBD_MARKERS_OBJECT_SET}/intrinsics.json)
set_tests_properties(cli.perceive_markers.objects_and_markers PROPERTIES FIXTURES_REQUIRED markers_cli_object_set
  PASS_REGULAR_EXPRESSION "table: normal[^\n]*\n  1 object landmark\\(s\\):\n    box [^\n]*\n  1 marker landmark[^\n]*\n    marker [0-9]")
# The same depth image as a CLOUD (the pre-marker path), intrinsics from the set's file.
add_test(NAME cli.perceive_markers.depth_as_cloud
  COMMAND pbd perceive ${PBD_MARKERS_OBJECT_SET}/frame_0000_depth.png --intrinsics ${PBD_MARKERS_OBJECT_SET}/intrinsics.json)
set_tests_properties(cli.perceive_markers.depth_as_cloud PROPERTIES FIXTURES_REQUIRED markers_cli_object_set
  PASS_REGULAR_EXPRESSION "table: normal[^\n]*\n  1 object landmark\\(s\\):\n    box ")
pbd_markers_cli_test(perceive_markers.no_input "error: give CLOUD file\\(s\\), --bag FILE or --image IMG" perceive)
pbd_markers_cli_test(perceive_markers.depth_without_image "error: --depth is the depth of --image IMG"
  perceive --depth ${PBD_MARKERS_SET}/frame_0000_depth.png)
pbd_markers_cli_test(perceive_markers.cloud_and_image "error: give either CLOUD file\\(s\\) or --image"
  perceive ${PBD_MARKERS_SET}/frame_0000_depth.png --image ${PBD_MARKERS_SET}/frame_0000_grey.png
  --intrinsics ${PBD_MARKERS_SET}/intrinsics.json)
pbd_markers_cli_test(eval_markers.json "\"detection_rate\": 1.0"
  eval-markers --json ${PBD_MARKERS_SET})

# Speech: recognition (Pocketsphinx), synthesis (eSpeak NG), WAV input, the listener,
# and `pbd listen` / `pbd say` through the binary.
include(${PROJECT_SOURCE_DIR}/bench/speech_library.cmake)
pbd_add_test(speech_tests SOURCES
  speech/audio_test.cpp
  speech/grammar_test.cpp
  speech/recognizer_test.cpp
  speech/listener_test.cpp
  speech/synthesizer_test.cpp
  speech/cli_speech_test.cpp
  speech/session_voice_test.cpp
  speech/speech_bench_test.cpp
  LIBS pbd::speech pbd_bench_speech
)
add_dependencies(speech_tests pbd)

# Perception: cloud IO, segmentation, ICP refinement, real recorded clouds.
pbd_add_test(perception_tests SOURCES
  perception/cloud_io_test.cpp
  perception/segmentation_test.cpp
  perception/segmentation_eval_test.cpp
  perception/segmentation_classes_test.cpp
  perception/refinement_test.cpp
  perception/turn_cue_test.cpp
  perception/nearest_index_test.cpp
  perception/real_clouds_test.cpp
  perception/localization_eval_test.cpp
  perception/frame_landmark_source_test.cpp
  perception/object_kind_test.cpp
  perception/segmentation_cell_index_test.cpp
  LIBS pbd::perception pbd::datasets
)
# The segmentation's internal helpers (perception/src/segmentation/common.h).
target_include_directories(perception_tests PRIVATE ${CMAKE_SOURCE_DIR}/perception/src)

# Recorded views with ground truth (BOP layout, own recordings) and their evaluation.
pbd_add_test(datasets_tests SOURCES
  datasets/synthetic_bop.cpp
  datasets/bop_reader_test.cpp
  datasets/ground_truth_box_test.cpp
  datasets/pose_spread_test.cpp
  datasets/bop_eval_test.cpp
  datasets/recorded_views_test.cpp
  LIBS pbd::datasets pbd::sim pbd::perception nlohmann_json::nlohmann_json
)


# `pbd serve`: the JSON API on the real stack, and its HTTP layer on a socket.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pbd_add_test(serve_tests SOURCES apps/serve_api_test.cpp apps/serve_guard_test.cpp apps/serve_faults_test.cpp
  apps/serve_preview_test.cpp
  apps/serve_backend_faults_test.cpp
  LIBS pbd_serve pbd_app_sim pbd::execution pbd::planning pbd::sim nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB SQLite::SQLite3)
# `pbd serve --speech` through the binary: a WAV of spoken commands in, the state over HTTP.
pbd_add_test(serve_speech_tests SOURCES speech/serve_speech_test.cpp
  LIBS pbd::speech nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB)
add_dependencies(serve_speech_tests pbd)

# The load test of `pbd serve` (bench/serve_load.cpp), short: 10 s at 20 requests/s, 20
# event streams, 4 editors, EXECUTE ACTION every 2 s. Fails on any unexpected error or an
# acknowledged edit missing from the library; the full run is scripts/load-test.sh.
if(TARGET pbd_serve_load)
  add_test(NAME serve_load_test COMMAND pbd_serve_load --pbd $<TARGET_FILE:pbd> --gui-dir ${CMAKE_SOURCE_DIR}/gui
    --duration 10 --rate 20 --skip-without-gui)
  set_tests_properties(serve_load_test PROPERTIES LABELS load SKIP_RETURN_CODE 77 TIMEOUT 180)
endif()

# The browser GUI in headless Chromium (playwright-core from gui/node_modules, installed by
# scripts/build-gui.sh). Skipped (exit 77) when /usr/bin/chromium is absent.
find_program(PBD_NODE node)
if(PBD_NODE)
  # 600 s: at load average 19 every check passed until REPEAT ACTION UNTIL DONE, which started
  # at 250 s, and the run was cut at 300 s.
  add_test(NAME gui_browser_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/serve_gui_test.mjs)
  set_tests_properties(gui_browser_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 600)
  # A novice programs the default pick-and-place by mouse alone (gizmo drags, menus,
  # buttons; no request of the test's own), shuffles, executes and reads the success.
  add_test(NAME gui_novice_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/novice_test.mjs)
  set_tests_properties(gui_novice_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 900)
  # The checked preview: a step edited so its move sweeps through a tall box shows the move
  # red and the box lit; a grasp step says what it may touch.
  add_test(NAME gui_safety_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/safety_test.mjs)
  set_tests_properties(gui_safety_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 600)
  # Drags of a pose in a row: each preview drawn before the next edit, none stale, no 409.
  add_test(NAME gui_preview_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/preview_test.mjs)
  set_tests_properties(gui_preview_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 600)
  # Frame warnings and the generalization check on a mis-programmed Task 1, from the page.
  add_test(NAME gui_generalization_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/generalization_gui_test.mjs)
  set_tests_properties(gui_generalization_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_TASKS_DIR=${CMAKE_SOURCE_DIR}/datasets/tasks;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 300)
  # The same on the paper's Task 5 (the place left relative to the plate it carries).
  add_test(NAME gui_generalization_task5_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/generalization_gui_test.mjs task5)
  set_tests_properties(gui_generalization_task5_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_TASKS_DIR=${CMAKE_SOURCE_DIR}/datasets/tasks;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 300)
  # The extensions' controls: free-dimension toggles, RECORD MOTION by gizmo drags and its
  # line, EXECUTE WITH OTHER ARM, REPEAT ACTION UNTIL DONE (docs/extensions.md).
  add_test(NAME gui_extensions_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/extensions_test.mjs)
  set_tests_properties(gui_extensions_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui;PBD_ARTIFACT_DIR=${CMAKE_BINARY_DIR}/test-artifacts"
    SKIP_RETURN_CODE 77 TIMEOUT 600)
  # A stranger's page (another origin, then a DNS-rebinding name) tries to drive the robot.
  add_test(NAME gui_cross_site_test COMMAND ${PBD_NODE} ${CMAKE_SOURCE_DIR}/tests/gui/serve_cross_site_test.mjs)
  set_tests_properties(gui_cross_site_test PROPERTIES
    ENVIRONMENT "PBD_CLI=$<TARGET_FILE:pbd>;PBD_GUI_DIR=${CMAKE_SOURCE_DIR}/gui"
    SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  message(WARNING "node not found: the browser test of the GUI (tests/gui) is not registered; run scripts/install-deps.sh")
endif()

# The simulated world, grasping and pushing, the head Kinect landmark source and the
# pick-and-place example end to end.
pbd_add_test(world_tests SOURCES
  apps/pick_place_test.cpp
  apps/push_test.cpp
  apps/sim_session_test.cpp
  apps/stack_cups_test.cpp
  apps/safety_traps_mujoco_test.cpp
  LIBS pbd_app_sim pbd::sim pbd::perception pbd::execution pbd::planning
)

# The 12-task benchmark: task directories, demonstrations, a small run.
pbd_add_test(benchmark_tasks_tests SOURCES
  apps/benchmark_tasks_test.cpp
  apps/benchmark_situations_test.cpp
  LIBS pbd_app_sim pbd::sim pbd::perception pbd::execution pbd::planning nlohmann_json::nlohmann_json
)
# Frame warnings on the shipped demonstrations and the generalization check.
pbd_add_test(generalization_tests SOURCES
  apps/generalization_test.cpp
  apps/situation_thumbnail_test.cpp
  apps/frame_warnings_heldout_test.cpp
  LIBS pbd_app_sim pbd::sim pbd::perception pbd::execution pbd::planning
)
# `pbd check-generalization`: a missing library is named, nothing runs.
add_test(NAME cli.check_generalization.no_library
         COMMAND pbd check-generalization --db ${CMAKE_BINARY_DIR}/no-such-library.db --action x)
set_tests_properties(cli.check_generalization.no_library PROPERTIES
  PASS_REGULAR_EXPRESSION "pbd: error: library .*no-such-library.db does not exist")
# `pbd benchmark tasks`: bad flags get clear errors before anything runs.
add_test(NAME cli.benchmark.bad_landmarks COMMAND pbd benchmark tasks --landmarks boxes --tasks 1)
set_tests_properties(cli.benchmark.bad_landmarks PROPERTIES
  PASS_REGULAR_EXPRESSION "pbd: error: --landmarks 'boxes': expected box, icp or both")
add_test(NAME cli.benchmark.unknown_task COMMAND pbd benchmark tasks --tasks 1,13 --quiet)
set_tests_properties(cli.benchmark.unknown_task PROPERTIES PASS_REGULAR_EXPRESSION "pbd: error: task '13' is not in")
add_test(NAME cli.benchmark.empty_task COMMAND pbd benchmark tasks --tasks 1,,2)
set_tests_properties(cli.benchmark.empty_task PROPERTIES PASS_REGULAR_EXPRESSION "pbd: error: --tasks '1,,2': an empty entry")
add_test(NAME cli.benchmark.bad_physics COMMAND pbd benchmark tasks --physics bullet)
set_tests_properties(cli.benchmark.bad_physics PROPERTIES
  PASS_REGULAR_EXPRESSION "pbd: error: --physics: physics 'bullet': expected 'kinematic' or 'mujoco'")
add_test(NAME cli.benchmark.bad_protocol COMMAND pbd benchmark tasks --protocol broad --tasks 1)
set_tests_properties(cli.benchmark.bad_protocol PROPERTIES
  PASS_REGULAR_EXPRESSION "pbd: error: --protocol: protocol 'broad': expected 'wide' or 'narrow'")
add_test(NAME cli.benchmark.bad_artifacts COMMAND pbd benchmark tasks --artifacts shadow,glare --tasks 1)
set_tests_properties(cli.benchmark.bad_artifacts PROPERTIES
  PASS_REGULAR_EXPRESSION "pbd: error: --artifacts: artifacts 'shadow,glare': unknown 'glare'")
add_test(NAME cli.benchmark.bad_svg COMMAND pbd benchmark tasks --tasks 4 --svg /no/such/dir/plot.svg)
set_tests_properties(cli.benchmark.bad_svg PROPERTIES PASS_REGULAR_EXPRESSION "pbd: error: --svg '/no/such/dir/plot.svg': cannot be written")
add_test(NAME cli.benchmark.bad_table COMMAND pbd benchmark tasks --tasks 4 --table /no/such/dir/table.txt)
set_tests_properties(cli.benchmark.bad_table PROPERTIES PASS_REGULAR_EXPRESSION "pbd: error: --table '/no/such/dir/table.txt': cannot be written")
# --json with --table: the JSON on stdout and the same run's table in the file (checked by cmake -P).
add_test(NAME cli.benchmark.json_and_table COMMAND ${CMAKE_COMMAND} -DPBD=$<TARGET_FILE:pbd>
  -DOUT=${CMAKE_CURRENT_BINARY_DIR}/benchmark_table.txt -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/benchmark_json_and_table.cmake)
add_test(NAME cli.benchmark.physics_task_json COMMAND pbd benchmark tasks --tasks 4 --situations 2 --landmarks box --json --quiet
  --physics kinematic)
set_tests_properties(cli.benchmark.physics_task_json PROPERTIES
  PASS_REGULAR_EXPRESSION "\"reason\": \"needs physics\".*\"total_successes\": 0,.*\"total_trials\": 2")
if(PBD_WITH_MUJOCO)
  # Without --physics the benchmark runs in the MuJoCo world, where the two-arm tray lift works.
  add_test(NAME cli.benchmark.mujoco_default_json COMMAND pbd benchmark tasks --tasks 4 --situations 1 --landmarks box
    --protocol narrow --clutter 0 --artifacts none --json --quiet)
  set_tests_properties(cli.benchmark.mujoco_default_json PROPERTIES
    PASS_REGULAR_EXPRESSION "\"total_successes\": 1,.*\"total_trials\": 1.*\"physics\": \"mujoco\"")
endif()

# `pbd demo-script`, `pbd execute`, `pbd trial` on the shipped example, as a user runs them.
set(PBD_WORLD_DB ${CMAKE_CURRENT_BINARY_DIR}/world_cli.db)
set(PBD_PICK_PLACE ${CMAKE_SOURCE_DIR}/datasets/examples/pick_place)
add_test(NAME cli.world_clean COMMAND ${CMAKE_COMMAND} -E rm -f ${PBD_WORLD_DB})
set_tests_properties(cli.world_clean PROPERTIES FIXTURES_SETUP world_clean)
add_test(NAME cli.demo_script COMMAND pbd demo-script ${PBD_PICK_PLACE}/demo.txt --scene ${PBD_PICK_PLACE}/scene.json
  --db ${PBD_WORLD_DB} --name "pick place" --quiet)
set_tests_properties(cli.demo_script PROPERTIES FIXTURES_REQUIRED world_clean FIXTURES_SETUP world_lib
  PASS_REGULAR_EXPRESSION "recorded action [0-9]+ 'pick place' \\(6 steps, 2 landmarks\\)")
function(pbd_world_cli_test name regex)
  add_test(NAME cli.${name} COMMAND pbd ${ARGN})
  set_tests_properties(cli.${name} PROPERTIES FIXTURES_REQUIRED world_lib PASS_REGULAR_EXPRESSION "${regex}")
endfunction()
pbd_world_cli_test(execute.ok "right hand: grasped snack box.*success criterion met"
  execute --db ${PBD_WORLD_DB} --action "pick place" --scene ${PBD_PICK_PLACE}/scene.json)
pbd_world_cli_test(execute.json "\"success_criterion_met\": true"
  execute --json --db ${PBD_WORLD_DB} --action 1 --scene ${PBD_PICK_PLACE}/scene.json)
pbd_world_cli_test(execute.unknown_action "error: no action 'nope' in"
  execute --db ${PBD_WORLD_DB} --action nope --scene ${PBD_PICK_PLACE}/scene.json)
pbd_world_cli_test(trial.json "\"successes\": 3,.*\"trials\": 3"
  trial --json --quiet --db ${PBD_WORLD_DB} --action "pick place" --scene ${PBD_PICK_PLACE}/scene.json --variations 3 --seed 11)
pbd_world_cli_test(trial.bad_physics "error: --physics: physics 'bullet': expected 'kinematic' or 'mujoco'"
  trial --db ${PBD_WORLD_DB} --action "pick place" --scene ${PBD_PICK_PLACE}/scene.json --physics bullet)
if(PBD_WITH_MUJOCO)
  pbd_world_cli_test(execute.mujoco "right hand: grasped snack box.*released snack box, comes to rest: table.*success criterion met"
    execute --physics mujoco --db ${PBD_WORLD_DB} --action "pick place" --scene ${PBD_PICK_PLACE}/scene.json)
endif()
pbd_world_cli_test(trial.no_criterion "error: scene file '.*tabletop_no_goal.json': success: needs exactly one"
  trial --db ${PBD_WORLD_DB} --action "pick place" --scene ${CMAKE_CURRENT_SOURCE_DIR}/sim/fixtures/tabletop_no_goal.json)
pbd_world_cli_test(demo_script.missing_scene "error: scene file '.*no_such.json': cannot be opened"
  demo-script ${PBD_PICK_PLACE}/demo.txt --scene ${PBD_PICK_PLACE}/no_such.json --db ${PBD_WORLD_DB})
pbd_world_cli_test(demo_script.missing_script "error: demo script '.*no_such.txt': cannot be opened"
  demo-script ${PBD_PICK_PLACE}/no_such.txt --db ${PBD_WORLD_DB})

# A bad --fine-model-grid is a usage error naming the flag (a negative value used to mean "not given").
add_test(NAME cli.fine_model_grid.negative COMMAND pbd eval-localization ${CMAKE_CURRENT_BINARY_DIR} --fine-model-grid -1)
set_tests_properties(cli.fine_model_grid.negative PROPERTIES PASS_REGULAR_EXPRESSION
  "error: --fine-model-grid: must be >= 0 m \\(0: voxel models\\), got -1")
# --images (the halves of a BOP scene's views): an unknown word, or given with --views, is a
# usage error naming the flag, before any file is read.
add_test(NAME cli.bop_images.unknown COMMAND pbd eval-localization --bop ${CMAKE_CURRENT_BINARY_DIR} --images half)
set_tests_properties(cli.bop_images.unknown PROPERTIES PASS_REGULAR_EXPRESSION
  "error: --images must be all, even or odd, not 'half'")
add_test(NAME cli.bop_images.with_views COMMAND pbd eval-localization --views no_such.json --images odd)
set_tests_properties(cli.bop_images.with_views PROPERTIES PASS_REGULAR_EXPRESSION
  "error: --images applies to --bop only")
add_test(NAME cli.fine_model_grid.not_a_number COMMAND pbd perceive no_such.pcd --fine-model-grid abc)
set_tests_properties(cli.fine_model_grid.not_a_number PROPERTIES PASS_REGULAR_EXPRESSION
  "error: --fine-model-grid: 'abc' is not a number")

# The ROS 1 bridge end to end (label ros): each test starts a real roscore on a free loopback
# port and the fake PR2 (pbd's SimRobot behind the PR2's topics, actions and services).
if(PBD_HAVE_ROS)
  add_executable(pbd_fake_pr2 ros/fake_pr2_main.cpp)
  target_link_libraries(pbd_fake_pr2 PRIVATE pbd_app_sim pbd::sim pbd::planning pbd::perception pbd_ros_msgs pbd_warnings)
  # The PointCloud2 conversion private to pbd::ros (ros/src/pointcloud2.h), and tests/ros/fake_scene.h.
  target_include_directories(pbd_fake_pr2 PRIVATE ${CMAKE_SOURCE_DIR}/ros/src ${CMAKE_CURRENT_SOURCE_DIR})
  add_executable(ros_tests ros/ros_robot_test.cpp ros/bag_test.cpp ros/bag_structure_test.cpp ros/serve_ros_test.cpp)
  target_include_directories(ros_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(ros_tests PRIVATE pbd_test_util GTest::gtest_main pbd::ros pbd_ros_msgs pbd::perception
                        pbd::sim nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB pbd_warnings)
  # bag_test writes compressed bags with rosbag itself (ros/src/pointcloud2.h makes the message).
  target_link_libraries(ros_tests PRIVATE pbd_rosbag)
  target_include_directories(ros_tests PRIVATE ${CMAKE_SOURCE_DIR}/ros/src)
  target_compile_definitions(ros_tests PRIVATE PBD_FAKE_PR2_PATH="$<TARGET_FILE:pbd_fake_pr2>"
                             PBD_CLI_PATH="$<TARGET_FILE:pbd>" PBD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(ros_tests pbd_fake_pr2 pbd)
  gtest_discover_tests(ros_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 240 LABELS ros)
endif()

# `cmake --install`, the .deb, the ROS package.
add_subdirectory(install)
# Benchmark regression guards: the check itself, then the guarded runs (label bench).
if(TARGET pbd_bench_check)
  pbd_add_test(bench_check_tests SOURCES bench/baseline_check_test.cpp LIBS pbd_bench_check_lib)
  include(${CMAKE_SOURCE_DIR}/bench/guarded.cmake)
endif()

# --shard I/N and `pbd merge-results`: the split, the checks, and per command the merged
# partials against one run (the real binary).
pbd_add_test(shard_tests SOURCES apps/shard_test.cpp LIBS pbd_shard nlohmann_json::nlohmann_json)
target_compile_definitions(shard_tests PRIVATE PBD_CLI_PATH="$<TARGET_FILE:pbd>")
add_dependencies(shard_tests pbd)
