# The driver of install.consumer (cmake -P; Testing/Install/CMakeLists.txt passes -D...):
#   1. cmake --install the build into a fresh PREFIX;
#   2. checks what the prefix holds: the package config, the public headers only, the
#      licence, phx, the plugin, and that ldd resolves every installed binary;
#   3. configures and builds consumer/ against PREFIX (CMAKE_PREFIX_PATH only, no VTK_DIR)
#      and runs its two programs (the mapper's frame against kappa * L; the C core), and
#      core_only/ (COMPONENTS core: no VTK loaded; other minor versions refused);
#   4. imports the Python package from PREFIX with /usr/bin/python3;
#   5. loads the ParaView plugin with pvpython from PV_PLUGIN_PATH=PREFIX/... (if built);
#   6. runs PREFIX/bin/phx --version.
# A failed step stops with its output. "skip (125)" from the consumer skips the test.
foreach(v BUILD_DIR SOURCE_DIR WORK GENERATOR PYTHON VERSION)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_consumer.cmake: -D${v}=... is missing")
  endif()
endforeach()
set(PREFIX ${WORK}/prefix)
set(CONSUMER_BUILD ${WORK}/consumer-build)
file(REMOVE_RECURSE ${PREFIX} ${CONSUMER_BUILD})

# Runs a command; stops the test when it fails (or returns the skip code 125).
function(step what)
  string(TIMESTAMP t0 "%s")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  string(TIMESTAMP t1 "%s")
  math(EXPR dt "${t1} - ${t0}")
  if(rc EQUAL 125)
    message("${out}")
    message(FATAL_ERROR "${what}: skip (125)")
  elseif(NOT rc EQUAL 0)
    message("${out}")
    message(FATAL_ERROR "FAIL: ${what} (exit ${rc}): ${ARGN}")
  endif()
  message("-- ${what}: ok (${dt} s)")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

step("install into ${PREFIX}" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX})

# What the prefix must hold, and must not.
set(must
  lib/cmake/ProjectedHexahedra/ProjectedHexahedraConfig.cmake
  lib/cmake/ProjectedHexahedra/ProjectedHexahedraConfigVersion.cmake
  lib/cmake/ProjectedHexahedra/ProjectedHexahedra-core-targets.cmake
  include/ProjectedHexahedra/phx.h include/ProjectedHexahedra/phx_ref.h
  include/ProjectedHexahedra/phx_sort.h include/ProjectedHexahedra/phx_gl.h
  include/ProjectedHexahedra/phx_gl_scene.h
  include/ProjectedHexahedra/vtkProjectedHexahedraMapper.h
  lib/libphx.a lib/libphx_gl.a lib/libvtkRenderingProjectedHexahedra.so
  lib/python3/dist-packages/projected_hexahedra/__init__.py
  share/licenses/ProjectedHexahedra/LICENSE
  bin/phx
  ${PLUGIN})
foreach(f IN LISTS must)
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "FAIL: the install has no ${f}")
  endif()
endforeach()
if(EXISTS ${PREFIX}/include/ProjectedHexahedra/phx_internal.h)
  message(FATAL_ERROR "FAIL: the private header phx_internal.h is installed")
endif()
file(GLOB wrapped ${PREFIX}/lib/python3/dist-packages/projected_hexahedra/vtkRenderingProjectedHexahedra*.so)
if(NOT wrapped)
  message(FATAL_ERROR "FAIL: no wrapped module in ${PREFIX}/lib/python3/dist-packages/projected_hexahedra")
endif()

# Every installed binary finds its libraries from the prefix alone (run paths, system VTK).
find_program(LDD ldd)
if(LDD)
  foreach(f bin/phx lib/libvtkRenderingProjectedHexahedra.so ${PLUGIN})
    list(APPEND binaries ${PREFIX}/${f})
  endforeach()
  foreach(f IN LISTS binaries wrapped)
    execute_process(COMMAND ${LDD} ${f} OUTPUT_VARIABLE out ERROR_VARIABLE out)
    if(out MATCHES "not found")
      message("${out}")
      message(FATAL_ERROR "FAIL: ldd ${f}: a library is not found")
    endif()
  endforeach()
  message("-- ldd: every library of the installed binaries resolves")
endif()

# The outside project: the install's config is found through CMAKE_PREFIX_PATH alone.
set(compilers)
foreach(lang C CXX)
  if(${lang}_COMPILER)
    list(APPEND compilers -DCMAKE_${lang}_COMPILER=${${lang}_COMPILER})
  endif()
endforeach()
step("configure consumer/" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/consumer -B ${CONSUMER_BUILD}
  -G ${GENERATOR} ${compilers} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX}
  -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
step("build consumer/" ${CMAKE_COMMAND} --build ${CONSUMER_BUILD})
step("phx_classify (C core and compositor)" ${CONSUMER_BUILD}/phx_classify)
message("${step_output}")

# A C user without VTK: COMPONENTS core, and the version file's answer.
set(CORE_BUILD ${WORK}/core-only-build)
file(REMOVE_RECURSE ${CORE_BUILD})
step("configure core_only/ (no VTK)" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/core_only -B ${CORE_BUILD}
  -G ${GENERATOR} ${compilers} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX}
  -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON -DPHX_CONSUMER_DIR=${SOURCE_DIR}/consumer)
step("build core_only/" ${CMAKE_COMMAND} --build ${CORE_BUILD})
step("phx_classify of core_only/" ${CORE_BUILD}/phx_classify)
step("phx_consumer (VTK module)" ${CONSUMER_BUILD}/phx_consumer)
message("${step_output}")

# Python from the prefix (with the VTK's own vtkmodules first when it is not the system's).
set(pythonpath ${PREFIX}/lib/python3/dist-packages)
if(EXTRA_PYTHONPATH)
  string(APPEND pythonpath ":${EXTRA_PYTHONPATH}")
endif()
step("python import from the prefix" ${CMAKE_COMMAND} -E env PYTHONPATH=${pythonpath}
  ${PYTHON} ${SOURCE_DIR}/check_python.py ${PREFIX})
message("${step_output}")

# The plugin from the prefix, through PV_PLUGIN_PATH (when it was built).
if(PLUGIN AND PVPYTHON)
  get_filename_component(plugin_dir ${PREFIX}/${PLUGIN} DIRECTORY)
  step("ParaView plugin from PV_PLUGIN_PATH" ${CMAKE_COMMAND} -E env PV_PLUGIN_PATH=${plugin_dir}
    ${PVPYTHON} ${SOURCE_DIR}/check_plugin.py ${PREFIX})
  message("${step_output}")
endif()

step("phx --version" ${PREFIX}/bin/phx --version)
string(STRIP "${step_output}" v)
if(NOT v STREQUAL "phx ${VERSION}")
  message(FATAL_ERROR "FAIL: ${PREFIX}/bin/phx --version says '${v}', not 'phx ${VERSION}'")
endif()
message("-- ${v}")
