bearnav_add_test(NAME view_tests SOURCES view_test.cpp LIBRARIES bearnav_view PkgConfig::CPP_HTTPLIB)

# The page in a real browser: a short sim repeat with --view, loaded twice by headless Chromium.
# Skips (exit 77) when chromium is not installed. The screenshot stays in the build tree.
add_test(NAME view_browser
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.sh ${PROJECT_BINARY_DIR}/bin/bearnav
          ${PROJECT_SOURCE_DIR}/configs ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties(view_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240)
