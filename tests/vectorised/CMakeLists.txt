# The compiled 3D loops stay vectorised (tests/vectorised/check_vectorised.py reads the AVX-512 clones
# of the optimised libraries). Optimised GCC builds on x86-64 without sanitizers only.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND CMAKE_OBJDUMP AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT QDSTAR_SANITIZE)
  add_test(NAME vectorised_loops
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_vectorised.py ${CMAKE_OBJDUMP}
                   $<TARGET_FILE:qdstar_sph> $<TARGET_FILE:qdstar_gravity>)
  set_tests_properties(vectorised_loops PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
endif()
