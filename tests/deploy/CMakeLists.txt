# The bundle of configs/sim-oval.json holds orb, histogram and sim.
bearnav_plugins_missing(missing orb histogram sim)
if(missing)
  message(STATUS "tests: deploy.bundle left out; it needs plugins this build does not build: ${missing}")
  return()
endif()
add_test(NAME deploy.bundle
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy.bundle PROPERTIES TIMEOUT 300)
