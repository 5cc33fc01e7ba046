# rfb_util: errors, atomic files; rfb_sim: model, importers, meshes, kinematics (no engine).
rfb_library(rfb_util DIRS util DEPS)
rfb_library(rfb_sim DIRS model mjcf urdf mesh kin
            DEPS rfb_util Eigen3::Eigen tinyxml2::tinyxml2 assimp::assimp urdfdom::urdfdom_model)
if(RFB_WITH_MUJOCO)
  # MuJoCo-side tools: 2.2.2-compatible model emission, compilation and parity checks.
  rfb_library(rfb_sim_mujoco DIRS mujoco DEPS rfb_sim mujoco::mujoco)
endif()

# rfb_engines: the Simulator interface, the Bullet backend, shared PD actuation and episode terms.
set(engine_deps rfb_sim PkgConfig::BULLET tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
if(RFB_WITH_MUJOCO)
  list(APPEND engine_deps rfb_sim_mujoco)
  add_compile_definitions(RFB_WITH_MUJOCO=1)
endif()
rfb_library(rfb_engines DIRS bullet control env DEPS ${engine_deps})
