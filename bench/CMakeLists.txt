rfb_library(rfb_metrics DIRS metrics DEPS Eigen3::Eigen)
# rfb_tables: one harness per ablation table (rows, JSON and Markdown), on top of the metrics.
rfb_library(rfb_tables DIRS tables DEPS rfb_metrics nlohmann_json::nlohmann_json fmt::fmt)

file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
if(RFB_WITH_TORCH)  # commands of the learned parts
  file(GLOB cli_torch_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/torch/*.cpp)
  list(APPEND cli_sources ${cli_torch_sources})
endif()
add_executable(rfb ${cli_sources})
target_link_libraries(rfb PRIVATE rfb_sim rfb_engines rfb_motion rfb_retarget rfb_metrics rfb_tables CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt rfb_warnings)
if(RFB_WITH_MUJOCO)
  target_link_libraries(rfb PRIVATE rfb_sim_mujoco)
  target_compile_definitions(rfb PRIVATE RFB_WITH_MUJOCO=1)
endif()
if(RFB_WITH_TORCH)
  target_link_libraries(rfb PRIVATE rfb_evaluator rfb_tracker)
  target_compile_definitions(rfb PRIVATE RFB_WITH_TORCH=1)
endif()

if(RFB_BUILD_BENCH)
  add_subdirectory(micro)
endif()
