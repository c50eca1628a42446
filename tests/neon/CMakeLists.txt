# The NEON kernel equals the scalar one: cross-compiled for aarch64, run under qemu-user; skipped
# when the cross compiler or qemu is absent.
add_test(NAME neon_matcher_under_qemu
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/neon_under_qemu.sh ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/aarch64)
set_tests_properties(neon_matcher_under_qemu PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
