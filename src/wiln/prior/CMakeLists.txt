# Localization prior (report §3.1): Madgwick attitude, skid-steer wheel odometry, the 100 Hz trajectory
# buffer, per-point scan deskewing, and the CSV / TUM files of the offline `wiln prior` command.
file(GLOB WILN_PRIOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
wiln_add_module(prior SOURCES ${WILN_PRIOR_SOURCES} DEPS wiln_core)
