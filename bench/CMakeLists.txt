rfb_library(rfb_metrics DIRS metrics DEPS Eigen3::Eigen)

file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(rfb ${cli_sources})
target_link_libraries(rfb PRIVATE rfb_sim rfb_engines rfb_motion rfb_metrics CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt rfb_warnings)
if(RFB_WITH_MUJOCO)
  target_link_libraries(rfb PRIVATE rfb_sim_mujoco)
  target_compile_definitions(rfb PRIVATE RFB_WITH_MUJOCO=1)
endif()

if(RFB_BUILD_BENCH)
  add_subdirectory(micro)
endif()
