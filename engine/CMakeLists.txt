# The DEM engine: no I/O, no JSON, no threading of its own.
add_library(vibroshear_engine STATIC
  scene.cpp
  wall_lattice.cpp
  neighbour_list.cpp
  contact_list.cpp
  placement.cpp
  system.cpp
  run.cpp
  lists.cpp
  histories.cpp
  energy.cpp
  checkpoint.cpp
  diagnostics.cpp
)
target_include_directories(vibroshear_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vibroshear_engine PUBLIC Eigen3::Eigen PRIVATE vibroshear_warnings vibroshear_arch)
# -fopenmp-simd: only the `omp simd` vectorisation hints; the engine has no threads.
target_compile_options(vibroshear_engine PRIVATE -O3 -fno-math-errno -fopenmp-simd
  # GCC 12 warns inside its own avx512fintrin.h (_mm512_undefined_pd): a false positive.
  -Wno-maybe-uninitialized)
