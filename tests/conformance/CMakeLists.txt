# Conformance of bearnav's own SURF and STAR with OpenCV contrib's output on the reference images in
# ../shared/reference/opencv-features (skipped when that folder is absent).
bearnav_add_test(NAME test_conformance
  SOURCES reference_data.cpp surf_conformance_test.cpp star_conformance_test.cpp)
add_dependencies(test_conformance bearnav_plugin_surf bearnav_plugin_star)
