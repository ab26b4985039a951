# The install, used as a user would (cmake/phx_install.cmake writes the package config):
#   install.consumer     installs this build into a fresh prefix under the build folder,
#                        builds consumer/ against it with find_package(ProjectedHexahedra)
#                        alone and runs it (run_consumer.cmake); renders, so it runs under
#                        the Makefile's xvfb-run like the other VTK tests
#   install.module_scan  an outside project that scans Module/vtk.module alone (as VTK's
#                        own module builds do) configures, and builds the module
# Both run after the whole build (ctest follows `cmake --build`).
# The plugin's file in the prefix and the pvpython that loads it, when it was built
# (cmake/phx_paraview_plugin.cmake; pvpython found by Testing/ParaView).
set(phx_plugin "")
set(phx_pvpython "")
if(PHX_PLUGIN_SUBDIR)
  set(phx_plugin lib/${PHX_PLUGIN_SUBDIR}/ProjectedHexahedra/ProjectedHexahedra.so)
  if(PHX_PVPYTHON)
    set(phx_pvpython ${PHX_PVPYTHON})
  endif()
endif()
add_test(NAME install.consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}
    -DGENERATOR=${CMAKE_GENERATOR}
    -DC_COMPILER=${CMAKE_C_COMPILER}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DPYTHON=/usr/bin/python3
    -DEXTRA_PYTHONPATH=${PHX_EXTRA_PYTHONPATH}
    -DVERSION=${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    -DPLUGIN=${phx_plugin}
    -DPVPYTHON=${phx_pvpython}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(install.consumer PROPERTIES
  TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "skip \\(125\\)"
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
  # It compiles a project: alone, so that it neither slows nor is slowed by tests beside it.
  RUN_SERIAL ON)

# Configure, generate and build the module in an outside project (module_scan/): a target
# or variable of the top level used by Module/CMakeLists.txt fails here.
add_test(NAME install.module_scan
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/module_scan
    -DWORK=${CMAKE_CURRENT_BINARY_DIR}/module-scan-build
    -DGENERATOR=${CMAKE_GENERATOR}
    -DC_COMPILER=${CMAKE_C_COMPILER}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DMODULE_DIR=${PROJECT_SOURCE_DIR}/Module
    -DVTK_DIR=${VTK_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_module_scan.cmake)
set_tests_properties(install.module_scan PROPERTIES
  TIMEOUT 600
  FAIL_REGULAR_EXPRESSION "ERR\\|;ERROR:"
  RUN_SERIAL ON)

# The README's CMake example is consumer/CMakeLists.txt's, verbatim.
add_test(NAME readme.cmake
  COMMAND ${CMAKE_COMMAND} -DREADME=${PROJECT_SOURCE_DIR}/README.md
          -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer/CMakeLists.txt
          -DMARKER=cmake-example -DFENCE=cmake -DCOMMENT=\#
          -P ${PROJECT_SOURCE_DIR}/cmake/phx_readme_check.cmake)
