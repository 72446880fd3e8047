# cmake/install.cmake: `cmake --install` writes the engine (and the readers) as a CMake package, so that another
# project's find_package(prescient REQUIRED COMPONENTS engine) works. Components:
#   engine  prescient::engine (prescient::core, prescient::promp, prescient::compensate): ProMP learning,
#           recognition, conditioning, the compensator, the model files; needs Eigen 3.4 alone
#   io      prescient::io: the dataset readers (plain CSV, Xsens MVN exports, the paper's layout); needs fmt
# The other modules (net, mocap, retarget, generate, eval, sim, wbc, video, runtime) are not installed yet: they
# carry paths of this source tree (the shipped data, the robot model) that an installed copy has no use for.
include(CMakePackageConfigHelpers)
set(PRESCIENT_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/prescient")

install(TARGETS prescient_core prescient_promp prescient_compensate prescient_engine
        EXPORT prescient_engine_targets ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT engine)
install(DIRECTORY include/prescient/core include/prescient/compensate
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/prescient" COMPONENT engine)
if(nlohmann_json_FOUND)
  install(DIRECTORY include/prescient/promp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/prescient" COMPONENT engine)
  set(PRESCIENT_ENGINE_MODEL_FILES ON)
else()
  install(DIRECTORY include/prescient/promp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/prescient" COMPONENT engine
          PATTERN model_io.hpp EXCLUDE)
  set(PRESCIENT_ENGINE_MODEL_FILES OFF)
endif()
install(EXPORT prescient_engine_targets NAMESPACE prescient:: FILE prescient-engine-targets.cmake
        DESTINATION "${PRESCIENT_INSTALL_CMAKEDIR}" COMPONENT engine)

if(PRESCIENT_HAVE_io)
  install(TARGETS prescient_io EXPORT prescient_io_targets ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
          COMPONENT io)
  install(DIRECTORY include/prescient/io DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/prescient" COMPONENT io)
  install(EXPORT prescient_io_targets NAMESPACE prescient:: FILE prescient-io-targets.cmake
          DESTINATION "${PRESCIENT_INSTALL_CMAKEDIR}" COMPONENT io)
endif()

configure_package_config_file(cmake/prescientConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/prescientConfig.cmake"
                              INSTALL_DESTINATION "${PRESCIENT_INSTALL_CMAKEDIR}")
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/prescientConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/prescientConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/prescientConfigVersion.cmake"
        DESTINATION "${PRESCIENT_INSTALL_CMAKEDIR}" COMPONENT engine)
