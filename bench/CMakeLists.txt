find_package(benchmark REQUIRED)

add_executable(bench_fv bench_fv.cpp)
target_compile_options(bench_fv PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(bench_fv PRIVATE debris benchmark::benchmark)

add_executable(bench_service bench_service.cpp)
target_compile_options(bench_service PRIVATE ${DEBRIS_WARNINGS})
target_compile_definitions(bench_service PRIVATE DEBRIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                 DEBRISD_PATH="$<TARGET_FILE:debrisd>")
target_link_libraries(bench_service PRIVATE debris_client benchmark::benchmark)
add_dependencies(bench_service debrisd)

add_executable(bench_smpm bench_smpm.cpp)
target_compile_options(bench_smpm PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(bench_smpm PRIVATE debris benchmark::benchmark)

add_executable(bench_accuracy bench_accuracy.cpp)
target_compile_options(bench_accuracy PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(bench_accuracy PRIVATE debris)

add_executable(bench_sph bench_sph.cpp)
target_compile_options(bench_sph PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(bench_sph PRIVATE debris benchmark::benchmark)

add_executable(bench_dem bench_dem.cpp)
target_compile_options(bench_dem PRIVATE ${DEBRIS_WARNINGS})
target_link_libraries(bench_dem PRIVATE debris)
