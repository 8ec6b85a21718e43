# Optional side-by-side benchmark against PCL and Open3D (Debian's libpcl-dev, libopen3d-dev):
#   WILN_WITH_BASELINES=1 ./scripts/install-deps
#   cmake -S . -B build -DWILN_BUILD_BASELINES=ON && cmake --build build --target bench_baselines
#   ./build/bench/baselines/bench_baselines
# Debian's VTK (pulled in by PCL's config) names MPI::MPI_C in its link interface.
enable_language(C)
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree features registration)
find_package(Open3D REQUIRED)
find_package(OpenMP)
add_executable(bench_baselines bench_baselines.cpp)
target_link_libraries(bench_baselines PRIVATE wiln ${PCL_LIBRARIES} Open3D::Open3D)
if(OpenMP_CXX_FOUND)
  target_link_libraries(bench_baselines PRIVATE OpenMP::OpenMP_CXX)
endif()
target_include_directories(bench_baselines SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_baselines PRIVATE ${PCL_DEFINITIONS} WILN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
