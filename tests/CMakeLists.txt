# Few test binaries (one per area), each discovered test by test by ctest.
if(RFB_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  set(RFB_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
  function(rfb_test_binary name dir)
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
    if(NOT sources)
      return()
    endif()
    add_executable(${name} ${sources} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main rfb_warnings)
    target_compile_definitions(${name} PRIVATE
      RFB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" RFB_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "RFB_CLI=$<TARGET_FILE:rfb>")
    add_dependencies(${name} rfb)
  endfunction()

  set(sim_deps rfb_sim rfb_engines)
  if(RFB_WITH_MUJOCO)
    list(APPEND sim_deps rfb_sim_mujoco)
  endif()
  rfb_test_binary(test_sim sim ${sim_deps})
  if(RFB_WITH_MUJOCO AND TARGET test_sim)  # tests that also ask libmujoco itself
    target_compile_definitions(test_sim PRIVATE RFB_WITH_MUJOCO=1)
  endif()
  rfb_test_binary(test_parity parity rfb_parity ${sim_deps})
  if(RFB_WITH_MUJOCO AND TARGET test_parity)
    target_compile_definitions(test_parity PRIVATE RFB_WITH_MUJOCO=1)
  endif()
  rfb_test_binary(test_motion motion rfb_motion rfb_metrics)
  rfb_test_binary(test_metrics metrics rfb_metrics rfb_tables)
  rfb_test_binary(test_training training rfb_training rfb_util)
  rfb_test_binary(test_retarget retarget rfb_retarget rfb_sim rfb_motion rfb_metrics)
  if(RFB_WITH_TORCH)  # the learned parts: one binary each, since every torch translation unit is slow
    rfb_test_binary(test_evaluator evaluator rfb_tables_torch rfb_evaluator rfb_motion rfb_metrics)
    rfb_test_binary(test_policy policy rfb_tracker rfb_ppopt rfb_retarget rfb_engines rfb_sim)
    rfb_test_binary(test_generator generator rfb_generator rfb_motion)
    rfb_test_binary(test_training_torch training/torch rfb_training_torch)
  endif()
  # The layer rules of DESIGN.md on every include; and the check itself, shown failing on a tree
  # with one broken include per rule (tests/data/layers/bad).
  add_test(NAME Layers.IncludesFollowTheRules
           COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
  add_test(NAME Layers.CheckCatchesEachBrokenRule
           COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/data/layers/bad -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
  set_tests_properties(Layers.CheckCatchesEachBrokenRule PROPERTIES PASS_REGULAR_EXPRESSION  # files in sorted order
    "methods/motion/uses_a_table.cpp:3: .*sim/env/uses_a_method.h:3: .*tests/uses_the_cli.cpp:2: .*3 include\\(s\\) break the layer rules")

  # The CI regression check: the quick profile, run afresh, against its committed baseline.
  if(RFB_WITH_TORCH AND RFB_WITH_MUJOCO)
    add_test(NAME QuickProfile.MatchesItsBaseline
             COMMAND rfb run ${PROJECT_SOURCE_DIR}/data/profiles/quick.toml --out ${CMAKE_BINARY_DIR}/runs/quick --force
                     --baseline ${PROJECT_SOURCE_DIR}/reports/baselines/quick.json)
  endif()
endif()

if(RFB_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
