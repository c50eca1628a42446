# Debian packages, one per install component (cpack -G DEB in the build folder):
#   bearnav                   the runtime library and the CLI, the example configs
#   bearnav-dev               the SDK: headers, CMake package, plugin helper, manifest tool
#   bearnav-benchmarks        bench, experiment, frontend-timing, robot-timing, map-bench
#   bearnav-plugin-<name>     one per plugin built, with the libraries that plugin needs
# dpkg-shlibdeps derives each package's library dependencies from its own ELF files, so only the
# package whose plugin links Cyclone DDS depends on it.
get_property(BEARNAV_PACKAGED_PLUGINS GLOBAL PROPERTY BEARNAV_BUILT_PLUGINS)

set(CPACK_GENERATOR DEB)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_PACKAGE_NAME bearnav)
set(CPACK_PACKAGE_VENDOR "bearnav")
set(CPACK_PACKAGE_CONTACT "bearnav maintainers <bearnav@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "visual teach and repeat navigation (BearNav)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Plugins and tools need libbearnav, which comes from the bearnav package rather than the system:
# dpkg-shlibdeps finds it here and the explicit Depends below name its package.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR}/lib)
set(same_version "bearnav (= ${PROJECT_VERSION})")

set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME bearnav)
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
  "visual teach and repeat navigation: the runtime library and the bearnav command\n"
  "Plugins (feature frontends, voting, localisers, robot backends) come in packages of their own.")
set(recommended "")
foreach(name orb histogram sim)
  if(name IN_LIST BEARNAV_PACKAGED_PLUGINS)
    list(APPEND recommended bearnav-plugin-${name})
  endif()
endforeach()
string(REPLACE ";" ", " CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "${recommended}")

set(CPACK_DEBIAN_SDK_PACKAGE_NAME bearnav-dev)
set(CPACK_COMPONENT_SDK_DESCRIPTION
  "bearnav SDK: headers and CMake package for building bearnav plugins")
set(CPACK_DEBIAN_SDK_PACKAGE_DEPENDS "${same_version}, libopencv-dev, nlohmann-json3-dev, cmake")

set(CPACK_DEBIAN_BENCHMARKS_PACKAGE_NAME bearnav-benchmarks)
set(CPACK_COMPONENT_BENCHMARKS_DESCRIPTION
  "bearnav benchmarks: the benchmark harness, the paper's closed-loop experiments, timings")
set(CPACK_DEBIAN_BENCHMARKS_PACKAGE_DEPENDS "${same_version}")

set(CPACK_COMPONENTS_ALL runtime sdk benchmarks)
foreach(name ${BEARNAV_PACKAGED_PLUGINS})
  string(TOUPPER "plugin-${name}" component)
  set(CPACK_DEBIAN_${component}_PACKAGE_NAME bearnav-plugin-${name})
  set(CPACK_COMPONENT_${component}_DESCRIPTION "bearnav plugin '${name}'")
  set(CPACK_DEBIAN_${component}_PACKAGE_DEPENDS "${same_version}")
  list(APPEND CPACK_COMPONENTS_ALL plugin-${name})
endforeach()

include(CPack)
