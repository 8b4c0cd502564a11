# pbd::datasets -- generated evaluation sets with ground truth (object views rendered by
# sim/, written with perception's PCD writer), recorded views with ground-truth poses (BOP
# layout), and the localization evaluations on them.
find_package(nlohmann_json 3.10 REQUIRED)
add_library(pbd_datasets
  src/object_views.cpp
  src/segmentation_scenes.cpp
  src/localization_eval.cpp
  src/bop.cpp
  src/ground_truth_box.cpp
  src/pose_spread.cpp
  src/bop_eval.cpp
  src/bop_eval_svg.cpp
  src/recorded_views.cpp
  src/json_fields.cpp
)
add_library(pbd::datasets ALIAS pbd_datasets)
target_include_directories(pbd_datasets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_datasets
  PUBLIC pbd::core pbd::perception pbd::sim
  PRIVATE nlohmann_json::nlohmann_json pbd_warnings)

# Installed as pbd::datasets (cmake/PbdInstall.cmake).
pbd_install_library(pbd_datasets)
