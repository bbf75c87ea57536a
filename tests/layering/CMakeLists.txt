# The dependency direction of #includes that CMake's per-target include directories cannot see
# (installed system headers): tests/layering/check_includes.py, and a test that it can fail.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME layering_includes COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.py ${PROJECT_SOURCE_DIR})
  add_test(NAME layering_check_can_fail COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_check_includes.py)
  set_tests_properties(layering_includes layering_check_can_fail PROPERTIES LABELS unit)
endif()
