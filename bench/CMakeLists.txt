rfb_library(rfb_metrics DIRS metrics DEPS Eigen3::Eigen)
# rfb_parity: the engine-parity scenarios, a Bullet-vs-MuJoCo comparison harness over sim/.
rfb_library(rfb_parity DIRS parity DEPS rfb_engines rfb_sim)
# rfb_tables: one harness per ablation table (rows, JSON and Markdown), on top of the metrics.
rfb_library(rfb_tables DIRS tables DEPS rfb_metrics rfb_util nlohmann_json::nlohmann_json fmt::fmt tomlplusplus::tomlplusplus)

# rfb: every command without libtorch; rfb-learn (beside it): the commands of the learned parts,
# which rfb runs for them (bench/cli/commands.h says why).
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(rfb ${cli_sources})
target_link_libraries(rfb PRIVATE rfb_sim rfb_engines rfb_parity rfb_motion rfb_retarget rfb_metrics rfb_tables CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt rfb_warnings)
if(RFB_WITH_MUJOCO)
  target_link_libraries(rfb PRIVATE rfb_sim_mujoco)
  target_compile_definitions(rfb PRIVATE RFB_WITH_MUJOCO=1)
endif()
if(RFB_WITH_TORCH)
  # The harnesses whose rows need the learned parts (the evaluator): rfb-learn only.
  rfb_library(rfb_tables_torch DIRS tables/torch DEPS rfb_tables rfb_evaluator rfb_motion fmt::fmt)
  file(GLOB cli_torch_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/torch/*.cpp)
  add_executable(rfb-learn ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp ${cli_torch_sources})
  target_link_libraries(rfb-learn PRIVATE rfb_tables_torch rfb_evaluator rfb_tracker rfb_generator rfb_engines rfb_sim rfb_motion rfb_metrics rfb_tables
                        CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt rfb_warnings)
  target_compile_definitions(rfb-learn PRIVATE RFB_LEARN=1)
  if(RFB_WITH_MUJOCO)
    target_link_libraries(rfb-learn PRIVATE rfb_sim_mujoco)
    target_compile_definitions(rfb-learn PRIVATE RFB_WITH_MUJOCO=1)
  endif()
  target_compile_definitions(rfb PRIVATE RFB_WITH_TORCH=1)
  add_dependencies(rfb rfb-learn)  # building rfb builds what it runs
endif()

if(RFB_BUILD_BENCH)
  add_subdirectory(micro)
endif()
