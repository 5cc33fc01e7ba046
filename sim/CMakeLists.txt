# rfb_util: errors, atomic files; rfb_sim: model, importers, meshes, kinematics (no engine).
rfb_library(rfb_util DIRS util DEPS)
rfb_library(rfb_sim DIRS model mjcf urdf mesh kin
            DEPS rfb_util Eigen3::Eigen tinyxml2::tinyxml2 assimp::assimp urdfdom::urdfdom_model)
if(RFB_WITH_MUJOCO)
  # MuJoCo-side tools: 2.2.2-compatible model emission, compilation and parity checks.
  rfb_library(rfb_sim_mujoco DIRS mujoco DEPS rfb_sim mujoco::mujoco)
endif()

# rfb_engines: the Simulator interface, the Bullet backend, shared PD actuation and episode terms.
rfb_library(rfb_engines DIRS bullet control env DEPS rfb_sim PkgConfig::BULLET)
if(RFB_WITH_MUJOCO)
  target_link_libraries(rfb_engines PUBLIC rfb_sim_mujoco)
  target_compile_definitions(rfb_engines PUBLIC RFB_WITH_MUJOCO=1)
endif()
