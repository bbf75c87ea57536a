# End to end: qdstard serve and the qdstar CLI over loopback TCP (submit, watch, export, kill -9 and
# restart, SIGTERM drain, cancel, bad input, a small sweep and its curve). Python standard library.
if(NOT TARGET qdstard OR NOT TARGET qdstar)
  return()
endif()
find_package(gRPC CONFIG REQUIRED)
# Many idle watch streams from one process, to count the server's threads while they wait.
add_executable(watch_many watch_many.cpp)
target_link_libraries(watch_many PRIVATE qdstar::warnings qdstar::options qdstar::proto gRPC::grpc++)
find_program(QDSTAR_E2E_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(QDSTAR_E2E_PYTHON)
  add_test(NAME service_e2e
    COMMAND ${QDSTAR_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/service_test.py $<TARGET_FILE:qdstard> $<TARGET_FILE:qdstar>
            ${CMAKE_CURRENT_BINARY_DIR}/work $<TARGET_FILE:watch_many>)
  set_tests_properties(service_e2e PROPERTIES LABELS "service;e2e" TIMEOUT 1800)
endif()
if(QDSTAR_E2E_PYTHON)
  # Load, bounded in time: 20 clients submitting, watching and listing for a minute.
  add_test(NAME service_load
    COMMAND ${QDSTAR_E2E_PYTHON} ${PROJECT_SOURCE_DIR}/tests/bench/service_bench.py $<TARGET_FILE:qdstard>
            $<TARGET_FILE:qdstar> ${CMAKE_CURRENT_BINARY_DIR}/load --load-seconds 60 --clients 20)
  set_tests_properties(service_load PROPERTIES LABELS "service;load" TIMEOUT 600)
endif()
if(QDSTAR_E2E_PYTHON)
  # Crash campaign: 20 kill -9 at random moments during a small sweep; every job completes with the
  # results of the uninterrupted sweep, bit for bit; no temporary file left; the store intact.
  add_test(NAME crash_campaign
    COMMAND ${QDSTAR_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/crash_campaign.py $<TARGET_FILE:qdstard> $<TARGET_FILE:qdstar>
            ${CMAKE_CURRENT_BINARY_DIR}/crash --kills 20)
  set_tests_properties(crash_campaign PROPERTIES LABELS "service;e2e;crash" TIMEOUT 1800)
endif()
if(QDSTAR_E2E_PYTHON)
  # `qdstard work`: a job run away from the store (issue 15), to its end, stopped by SIGTERM and
  # resumed (the same summary), and a worker that cannot start.
  add_test(NAME work_e2e
    COMMAND ${QDSTAR_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/work_test.py $<TARGET_FILE:qdstard> ${CMAKE_CURRENT_BINARY_DIR}/work-cmd)
  set_tests_properties(work_e2e PROPERTIES LABELS "service;e2e" TIMEOUT 900)
endif()
if(QDSTAR_E2E_PYTHON)
  # The Slurm executor against a single-node Slurm (deploy/slurm-local.sh; as root, else skipped):
  # a sweep equal to the local executor's bit for bit, cancel, kill -9 of the server, scancel from
  # outside, a worker that cannot start, the server's CPU while it waits. Alone (RUN_SERIAL): it
  # times the executors against each other.
  add_test(NAME slurm_e2e
    COMMAND ${QDSTAR_E2E_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.py $<TARGET_FILE:qdstard> $<TARGET_FILE:qdstar>
            ${CMAKE_CURRENT_BINARY_DIR}/slurm)
  set_tests_properties(slurm_e2e PROPERTIES LABELS "service;e2e;slurm" TIMEOUT 2400 RUN_SERIAL TRUE)
endif()
