# libFuzzer harnesses, one per reader (clang only): cmake -DWILN_BUILD_FUZZ=ON with CXX=clang++.
# The reader sources are compiled again here with coverage + ASan + UBSan instrumentation, so the fuzzers do
# not depend on how wiln_core itself was built. Run them with scripts/fuzz.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WILN_BUILD_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
endif()

set(WILN_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                    -fno-omit-frame-pointer -g -O1)
file(GLOB WILN_FUZZ_IO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/wiln/core/io/*.cpp)
add_library(wiln_io_fuzz STATIC ${WILN_FUZZ_IO_SOURCES} ${PROJECT_SOURCE_DIR}/src/wiln/core/point_cloud.cpp
                                ${PROJECT_SOURCE_DIR}/src/wiln/core/error.cpp)
target_include_directories(wiln_io_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(wiln_io_fuzz PUBLIC Eigen3::Eigen PRIVATE wiln_options)
target_compile_options(wiln_io_fuzz PRIVATE ${WILN_FUZZ_FLAGS})

foreach(fmt ply pcd vtk csv kitti)
  add_executable(fuzz_${fmt} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${fmt} PRIVATE WILN_FUZZ_FORMAT_${fmt})
  target_compile_options(fuzz_${fmt} PRIVATE ${WILN_FUZZ_FLAGS})
  target_link_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${fmt} PRIVATE wiln_io_fuzz wiln_options)
endforeach()

# The map database's cell blob decoder (store/cell_codec.cpp), with the same instrumentation.
add_library(wiln_cell_fuzz STATIC ${PROJECT_SOURCE_DIR}/src/wiln/store/cell_codec.cpp
                                  ${PROJECT_SOURCE_DIR}/src/wiln/core/point_cloud.cpp
                                  ${PROJECT_SOURCE_DIR}/src/wiln/core/error.cpp)
target_include_directories(wiln_cell_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(wiln_cell_fuzz PUBLIC Eigen3::Eigen ZLIB::ZLIB PRIVATE wiln_options)
target_compile_options(wiln_cell_fuzz PRIVATE ${WILN_FUZZ_FLAGS})
add_executable(fuzz_cell fuzz_cell.cpp)
target_compile_options(fuzz_cell PRIVATE ${WILN_FUZZ_FLAGS})
target_link_options(fuzz_cell PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_cell PRIVATE wiln_cell_fuzz wiln_options)

# sensor_msgs/PointCloud2 → PointCloud (ros/bag/src/cloud.cpp: no ROS header in it, so no ROS needed here).
add_library(wiln_cloud_message_fuzz STATIC ${PROJECT_SOURCE_DIR}/ros/bag/src/cloud.cpp
                                           ${PROJECT_SOURCE_DIR}/src/wiln/core/point_cloud.cpp
                                           ${PROJECT_SOURCE_DIR}/src/wiln/core/error.cpp)
target_include_directories(wiln_cloud_message_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/ros/bag/include)
target_link_libraries(wiln_cloud_message_fuzz PUBLIC Eigen3::Eigen PRIVATE wiln_options)
target_compile_options(wiln_cloud_message_fuzz PRIVATE ${WILN_FUZZ_FLAGS})
add_executable(fuzz_cloud_message fuzz_cloud_message.cpp)
target_compile_options(fuzz_cloud_message PRIVATE ${WILN_FUZZ_FLAGS})
target_link_options(fuzz_cloud_message PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_cloud_message PRIVATE wiln_cloud_message_fuzz wiln_options)

# ROS 1 bag reading (ros/bag: wiln's raw record scan and chunk check, then rosbag_storage), when the adapter is
# built. The adapter's sources are compiled again with the instrumentation; rosbag_storage itself is not
# instrumented (a crash in it still ends the run; it shows where wiln's checks let a bad file through).
if(TARGET wiln_ros_bag)
  file(GLOB WILN_FUZZ_BAG_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/ros/bag/src/*.cpp)
  add_library(wiln_bag_fuzz STATIC ${WILN_FUZZ_BAG_SOURCES})
  target_include_directories(wiln_bag_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/ros/bag/include)
  target_link_libraries(wiln_bag_fuzz PUBLIC wiln_core wiln_prior wiln_sim PRIVATE wiln_ros_msgs wiln_ros_deps wiln_options)
  target_compile_options(wiln_bag_fuzz PRIVATE ${WILN_FUZZ_FLAGS})
  add_executable(fuzz_bag fuzz_bag.cpp)
  target_compile_options(fuzz_bag PRIVATE ${WILN_FUZZ_FLAGS})
  target_link_options(fuzz_bag PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_bag PRIVATE wiln_bag_fuzz wiln_options)
endif()
