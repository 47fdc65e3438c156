# slung's Python package: python/slung (pure Python, the documented API) plus the native
# module _slung (pybind11 from Debian), assembled in ${CMAKE_BINARY_DIR}/python/slung so that
# `PYTHONPATH=build/python /usr/bin/python3 -c "import slung"` works after `make`.
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE /usr/bin/python3)  # Debian's, which sees python3-numpy
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(WARNING "pybind11 not found (Debian: pybind11-dev python3-dev): no Python bindings")
  return()
endif()

set(SLUNG_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/slung)
pybind11_add_module(slung_python src/module.cpp)
set_target_properties(slung_python PROPERTIES OUTPUT_NAME _slung
  LIBRARY_OUTPUT_DIRECTORY ${SLUNG_PYTHON_DIR})
target_link_libraries(slung_python PRIVATE slung_io slung_campaign slung_warnings)
# the pure-Python files, copied next to the native module at every build
set(SLUNG_PY_FILES slung/__init__.py slung/py.typed)
foreach(f ${SLUNG_PY_FILES})
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND SLUNG_PY_OUTPUTS ${CMAKE_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(slung_python_files ALL DEPENDS ${SLUNG_PY_OUTPUTS})
add_dependencies(slung_python slung_python_files)
set(SLUNG_PYTHON_PATH ${CMAKE_BINARY_DIR}/python PARENT_SCOPE)

# installed into Debian's dist-packages layout under the prefix
install(TARGETS slung_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/slung)
install(FILES ${SLUNG_PY_FILES} DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/slung)
