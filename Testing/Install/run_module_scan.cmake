# The driver of install.module_scan (cmake -P): a fresh configure and build of
# module_scan/, which scans Module/vtk.module alone.
file(REMOVE_RECURSE ${WORK})
foreach(step configure build)
  if(step STREQUAL "configure")
    set(cmd ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK} -G ${GENERATOR}
      -DCMAKE_C_COMPILER=${C_COMPILER} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
      -DCMAKE_BUILD_TYPE=Release -DPHX_MODULE_DIR=${MODULE_DIR} -DVTK_DIR=${VTK_DIR})
  else()
    set(cmd ${CMAKE_COMMAND} --build ${WORK})
  endif()
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message("${out}")
    message(FATAL_ERROR "FAIL: ${step} of the outside module project (exit ${rc})")
  endif()
  message("-- ${step}: ok")
endforeach()
