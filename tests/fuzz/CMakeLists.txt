# Fuzzing of the scene front door (server/convert.cpp, server/records.cpp): the target
# fuzz_scene.cpp, and, unless it is built for libFuzzer, the standalone driver fuzz_main.cpp that
# replays the seed corpus (corpus/*.json) and deterministic mutations of it. The smoke test runs in
# every build (so the sanitizer build runs it under ASan + UBSan).
#
# libFuzzer (clang only): CC=clang CXX=clang++ cmake -DQDSTAR_SANITIZE=ON -DQDSTAR_FUZZ_LIBFUZZER=ON ...,
# then ./fuzz_scene -max_total_time=600 -timeout=10 NEW_UNITS_DIR tests/fuzz/corpus (no smoke test then).
if(NOT TARGET qdstard)
  return()
endif()

option(QDSTAR_FUZZ_LIBFUZZER "Build fuzz_scene with -fsanitize=fuzzer (clang) instead of the replay driver" OFF)
find_package(nlohmann_json CONFIG REQUIRED)
set(server_dir ${PROJECT_SOURCE_DIR}/server)

if(QDSTAR_FUZZ_LIBFUZZER AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "QDSTAR_FUZZ_LIBFUZZER needs clang (-fsanitize=fuzzer); this is ${CMAKE_CXX_COMPILER_ID}")
endif()
if(QDSTAR_FUZZ_LIBFUZZER)
  add_executable(fuzz_scene fuzz_scene.cpp ${server_dir}/convert.cpp ${server_dir}/json_check.cpp ${server_dir}/records.cpp)
  target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
else()
  add_executable(fuzz_scene fuzz_scene.cpp fuzz_main.cpp ${server_dir}/convert.cpp ${server_dir}/json_check.cpp ${server_dir}/records.cpp)
endif()
target_include_directories(fuzz_scene PRIVATE ${server_dir})
if(QDSTAR_SANITIZE)
  # Not part of GCC's -fsanitize=undefined: a double too large for the integer it is cast to
  # (the particle estimates of scene_particles in records.cpp).
  target_compile_options(fuzz_scene PRIVATE -fsanitize=float-cast-overflow)
endif()
target_link_libraries(fuzz_scene PRIVATE qdstar::warnings qdstar::options qdstar::engine qdstar::proto qdstar::storage
                                         nlohmann_json::nlohmann_json)

if(NOT QDSTAR_FUZZ_LIBFUZZER)
  # 20000 mutations: about 1 s in Release and 7 s under ASan + UBSan (measured on 2 idle cores).
  add_test(NAME fuzz_scene_smoke
    COMMAND fuzz_scene --corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus --runs 20000 --seed 1)
  set_tests_properties(fuzz_scene_smoke PROPERTIES LABELS unit TIMEOUT 600)
endif()
