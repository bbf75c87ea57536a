# Benchmarks: qdstar_bench runs one configuration (JSON line); run_benchmarks.py writes docs/benchmarks.md.
if(QDSTAR_BUILD_BENCH)
  add_executable(qdstar_bench bench_hydro.cpp)
  target_link_libraries(qdstar_bench PRIVATE qdstar::engine qdstar::results_json qdstar::warnings)
endif()
if(QDSTAR_BUILD_BENCH)
  add_executable(qdstar_bench_gravity bench_gravity.cpp)
  target_link_libraries(qdstar_bench_gravity PRIVATE qdstar::gravity qdstar::warnings)
endif()
