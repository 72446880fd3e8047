# prescient: prescient teleoperation of humanoid robots (Penco, Mouret, Ivaldi, Humanoids 2023).
cmake_minimum_required(VERSION 3.25)
project(prescient VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(PRESCIENT_WERROR "Treat compiler warnings as errors" OFF)
option(PRESCIENT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PRESCIENT_BUILD_TESTS "Build the GoogleTest suite" ON)
# the LSTM baseline of Figs. S6-S7 needs libtorch (Debian's libtorch-dev): AUTO builds it when found, ON requires
# it, OFF leaves it out (the core never needs it; the sanitizer build of scripts/test.sh uses OFF)
set(PRESCIENT_LSTM "AUTO" CACHE STRING "Build the libtorch LSTM baseline: AUTO, ON or OFF")
set_property(CACHE PRESCIENT_LSTM PROPERTY STRINGS AUTO ON OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# GCC 12 at -O3 reports false -Wrestrict on std::string concatenation (GCC bug 105329)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(PRESCIENT_WERROR)
  add_compile_options(-Werror)
endif()
# a unity build (-DCMAKE_UNITY_BUILD=ON, the sanitizer build of scripts/test.sh: a third of its time) compiles each
# .cpp as an #include of a batch file, where GCC takes an Impl's member of an anonymous-namespace type for an ODR
# hazard across files; it is not one (the batch is still one translation unit)
if(CMAKE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-subobject-linkage)
endif()
if(PRESCIENT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # the sanitizers' instrumentation makes GCC 12 report false -Wmaybe-uninitialized inside libstdc++ (std::regex)
  add_compile_options(-Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

# Eigen is the only package the engine (prescient::engine: ProMPs, recognition, conditioning, the compensator) needs.
# Everything else is looked for; a module whose packages are missing is switched off with a message naming them.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 QUIET)
find_package(CLI11 QUIET)
find_package(fmt QUIET)
find_package(spdlog QUIET)
find_package(Threads)
find_package(OpenSSL 3 COMPONENTS Crypto)  # HMAC-SHA256 of the link packets (libcrypto only)
find_package(PkgConfig QUIET)
find_package(mujoco QUIET)
if(mujoco_FOUND)
  # Debian's MuJoCo 2.2.2 config lists /usr/include/libqhull_r/ (only there with libqhull-dev): drop it if absent
  get_target_property(_mujoco_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT EXISTS /usr/include/libqhull_r)
    list(FILTER _mujoco_inc EXCLUDE REGEX "libqhull_r")
    set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_mujoco_inc}")
  endif()
endif()
if(PkgConfig_FOUND)
  pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)   # only the QP validation tests and benchmarks use Ipopt
  pkg_check_modules(GST QUIET IMPORTED_TARGET gstreamer-1.0)
endif()
# sim opens libEGL / libOSMesa at run time (src/sim/camera.cpp says why): it needs their headers and libdl, not
# their libraries
find_path(PRESCIENT_EGL_INCLUDE_DIR EGL/egl.h)
find_path(PRESCIENT_OSMESA_INCLUDE_DIR GL/osmesa.h)
set(PRESCIENT_HAVE_EGL OFF)
if(PRESCIENT_EGL_INCLUDE_DIR AND PRESCIENT_OSMESA_INCLUDE_DIR AND EXISTS "${PRESCIENT_EGL_INCLUDE_DIR}/EGL/egl.h"
   AND EXISTS "${PRESCIENT_OSMESA_INCLUDE_DIR}/GL/osmesa.h")
  set(PRESCIENT_HAVE_EGL ON)
endif()
# what to install for each missing package, for the messages
set(_need_nlohmann_json_FOUND "nlohmann-json3-dev")
set(_need_fmt_FOUND "libfmt-dev")
set(_need_spdlog_FOUND "libspdlog-dev")
set(_need_CLI11_FOUND "libcli11-dev")
set(_need_OpenSSL_FOUND "libssl-dev")
set(_need_Threads_FOUND "a threads library")
set(_need_mujoco_FOUND "MuJoCo (libmujoco-dev)")
set(_need_GST_FOUND "GStreamer 1.22 (libgstreamer1.0-dev)")
set(_need_PRESCIENT_HAVE_EGL "the EGL and OSMesa headers (libegl-dev, libosmesa6-dev)")

# where the CLI finds the shipped data and the plotting interpreter by default
set(PRESCIENT_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data" CACHE PATH "Shipped datasets and robot model")
set(PRESCIENT_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter with Debian's matplotlib, for plots")

# prescient_module(NAME DEPS ... [NEEDS VAR ...]): one static library per module, from src/NAME/*.cpp, built when
# every NEEDS variable is true and every prescient_* module of DEPS is built; otherwise switched off with a message
# (PRESCIENT_HAVE_<NAME> says which). Modules only depend on modules above them (see docs/architecture.md).
set(PRESCIENT_MODULES_OFF "")
function(prescient_module name)
  cmake_parse_arguments(ARG "" "" "DEPS;NEEDS" ${ARGN})
  set(missing "")
  foreach(need IN LISTS ARG_NEEDS)
    if(NOT ${need})
      list(APPEND missing "${_need_${need}}")
    endif()
  endforeach()
  foreach(dep IN LISTS ARG_DEPS)
    if(dep MATCHES "^prescient_(.+)$" AND NOT TARGET ${dep})
      list(APPEND missing "the ${CMAKE_MATCH_1} module")
    endif()
  endforeach()
  if(missing)
    list(REMOVE_DUPLICATES missing)
    list(JOIN missing ", " text)
    message(STATUS "prescient: module ${name} OFF: needs ${text}")
    set(PRESCIENT_HAVE_${name} OFF PARENT_SCOPE)
    set(PRESCIENT_MODULES_OFF ${PRESCIENT_MODULES_OFF} ${name} PARENT_SCOPE)
    return()
  endif()
  set(PRESCIENT_HAVE_${name} ON PARENT_SCOPE)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp")
  if(sources)
    set(scope PUBLIC)
    add_library(prescient_${name} STATIC ${sources})
    # static archives linked into the Python module and other projects' shared libraries
    set_target_properties(prescient_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()  # a module with headers only (so far)
    set(scope INTERFACE)
    add_library(prescient_${name} INTERFACE)
  endif()
  set_target_properties(prescient_${name} PROPERTIES EXPORT_NAME ${name})
  add_library(prescient::${name} ALIAS prescient_${name})
  target_include_directories(prescient_${name} ${scope} "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
                             "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  target_link_libraries(prescient_${name} ${scope} ${ARG_DEPS})
  # the build tree's data and interpreter; an installed module carries no path of this source tree
  target_compile_definitions(prescient_${name} ${scope}
    "$<BUILD_INTERFACE:PRESCIENT_DATA_DIR=\"${PRESCIENT_DATA_DIR}\";PRESCIENT_PYTHON=\"${PRESCIENT_PYTHON}\">")
endfunction()
include(GNUInstallDirs)

# the engine: Eigen only (core holds no file reader, promp and compensate no socket or simulator)
prescient_module(core DEPS Eigen3::Eigen)
prescient_module(promp DEPS prescient_core)
# the model file is JSON (nlohmann-json, header-only: a build-time need, not part of the engine's interface); without
# it the engine is built without model files
if(nlohmann_json_FOUND)
  target_link_libraries(prescient_promp PRIVATE "$<BUILD_INTERFACE:nlohmann_json::nlohmann_json>")
else()
  get_target_property(_promp_sources prescient_promp SOURCES)
  list(FILTER _promp_sources EXCLUDE REGEX "model_io\\.cpp$")
  set_target_properties(prescient_promp PROPERTIES SOURCES "${_promp_sources}")
  message(STATUS "prescient: the engine's model files (promp/model_io.hpp) OFF: needs nlohmann-json3-dev")
endif()
prescient_module(compensate DEPS prescient_promp)
add_library(prescient_engine INTERFACE)
target_link_libraries(prescient_engine INTERFACE prescient_core prescient_promp prescient_compensate)
set_target_properties(prescient_engine PROPERTIES EXPORT_NAME engine)
add_library(prescient::engine ALIAS prescient_engine)

# the rest of the system
prescient_module(io DEPS prescient_core fmt::fmt NEEDS fmt_FOUND)
prescient_module(net DEPS prescient_core OpenSSL::Crypto Threads::Threads nlohmann_json::nlohmann_json fmt::fmt
                 NEEDS OpenSSL_FOUND Threads_FOUND nlohmann_json_FOUND fmt_FOUND)
prescient_module(mocap DEPS prescient_io prescient_net spdlog::spdlog NEEDS spdlog_FOUND)
prescient_module(eval DEPS prescient_compensate prescient_io nlohmann_json::nlohmann_json
                 NEEDS nlohmann_json_FOUND)
prescient_module(retarget DEPS prescient_io nlohmann_json::nlohmann_json NEEDS nlohmann_json_FOUND)
prescient_module(generate DEPS prescient_retarget prescient_io)
prescient_module(sim DEPS prescient_core mujoco::mujoco Eigen3::Eigen ${CMAKE_DL_LIBS}
                 NEEDS mujoco_FOUND PRESCIENT_HAVE_EGL)
# wbc: the QP solver and the whole-body controller, whose kinematics are MuJoCo's (the plant's model)
prescient_module(wbc DEPS prescient_io prescient_sim nlohmann_json::nlohmann_json NEEDS nlohmann_json_FOUND)
# video: VP8 over RTP and WebM files through GStreamer 1.22 core (appsrc/appsink driven by their action signals, no
# gstreamer-app library). GStreamer's headers are SYSTEM includes (they do not pass -Wconversion/-Wpedantic) and
# reach only src/video: the public headers hold no GStreamer type.
prescient_module(video DEPS prescient_core PkgConfig::GST Threads::Threads NEEDS GST_FOUND Threads_FOUND)
if(PRESCIENT_HAVE_video)
  target_include_directories(prescient_video SYSTEM PRIVATE ${GST_INCLUDE_DIRS})
endif()
# runtime: the operator and robot processes and the demo, the only place that wires the modules together
prescient_module(runtime DEPS prescient_net prescient_compensate prescient_wbc prescient_retarget prescient_mocap
                 prescient_eval prescient_video Threads::Threads)

# lstm: optional, only with libtorch. Its public headers hold no torch type; torch's headers are SYSTEM includes
# (they do not pass -Wshadow/-Wconversion/-Wpedantic) and reach only src/lstm.
set(PRESCIENT_HAVE_LSTM OFF)
string(TOUPPER "${PRESCIENT_LSTM}" _lstm_mode)
if(NOT _lstm_mode STREQUAL "OFF" AND PRESCIENT_HAVE_eval)
  if(_lstm_mode STREQUAL "ON")
    find_package(Torch REQUIRED)
  else()
    find_package(Torch QUIET)
  endif()
  if(Torch_FOUND)
    set(PRESCIENT_HAVE_LSTM ON)
  endif()
endif()
if(PRESCIENT_HAVE_LSTM)
  prescient_module(lstm DEPS prescient_eval prescient_promp Threads::Threads)
  target_link_libraries(prescient_lstm PRIVATE torch)
  get_target_property(_torch_inc torch INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(prescient_lstm SYSTEM PRIVATE ${_torch_inc})
  message(STATUS "prescient: LSTM baseline ON (libtorch ${Torch_VERSION})")
else()
  message(STATUS "prescient: LSTM baseline OFF (PRESCIENT_LSTM=${PRESCIENT_LSTM}; libtorch-dev not found or disabled)")
endif()

# the installable package: find_package(prescient REQUIRED COMPONENTS engine [io]) in another project
include(cmake/install.cmake)

# the CLI: one executable, one file per subcommand; it needs every module but lstm
set(_cli_missing ${PRESCIENT_MODULES_OFF})
foreach(need CLI11_FOUND spdlog_FOUND)
  if(NOT ${need})
    list(APPEND _cli_missing "${_need_${need}}")
  endif()
endforeach()
if(_cli_missing)
  list(JOIN _cli_missing ", " _text)
  message(STATUS "prescient: the prescient CLI OFF: needs ${_text}")
else()
  file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/apps/prescient/*.cpp")
  add_executable(prescient_cli ${cli_sources})
  set_target_properties(prescient_cli PROPERTIES OUTPUT_NAME prescient)
  target_link_libraries(prescient_cli PRIVATE prescient_core prescient_io prescient_promp prescient_compensate
                        prescient_eval prescient_wbc prescient_net prescient_mocap prescient_retarget
                        prescient_generate prescient_runtime prescient_video CLI11::CLI11 spdlog::spdlog
                        Threads::Threads)
  if(PRESCIENT_HAVE_LSTM)
    target_link_libraries(prescient_cli PRIVATE prescient_lstm)
    target_compile_definitions(prescient_cli PRIVATE PRESCIENT_HAVE_LSTM=1)
  endif()
endif()
if(NOT PRESCIENT_MODULES_OFF)
  message(STATUS "prescient: every module ON")
endif()

if(PRESCIENT_BUILD_TESTS)
  find_package(GTest QUIET)
  if(NOT GTest_FOUND)
    message(STATUS "prescient: tests OFF: needs GoogleTest (libgtest-dev)")
    set(PRESCIENT_BUILD_TESTS OFF)
  endif()
endif()
if(PRESCIENT_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  # one test executable per module: tests/NAME/*.cpp -> test_NAME, when the module and every target it links are built
  function(prescient_tests name)
    if(NOT PRESCIENT_HAVE_${name})
      return()
    endif()
    foreach(lib IN LISTS ARGN)
      if((lib MATCHES "^prescient_" OR lib MATCHES "::") AND NOT TARGET ${lib})
        message(STATUS "prescient: test_${name} OFF: needs ${lib}")
        return()
      endif()
    endforeach()
    file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/${name}/*.cpp")
    if(sources)
      add_executable(test_${name} ${sources})
      target_link_libraries(test_${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
      # allocation-counting tests replace operator new/delete over malloc/free, which GCC 12 under the sanitizers
      # misreads as mismatched pairs
      target_compile_options(test_${name} PRIVATE -Wno-mismatched-new-delete)
      target_include_directories(test_${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/tests")
      target_compile_definitions(test_${name} PRIVATE PRESCIENT_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60)
    endif()
  endfunction()
  # the counting allocator of the allocation tests (tests/counting_allocator.hpp): it replaces the global operator
  # new/delete (and malloc outside the sanitizer builds) of every test executable that links it
  add_library(prescient_test_alloc STATIC tests/support/counting_allocator.cpp)
  target_include_directories(prescient_test_alloc PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/tests")
  target_compile_options(prescient_test_alloc PRIVATE -Wno-mismatched-new-delete)
  prescient_tests(core prescient_core)
  prescient_tests(io prescient_io)
  prescient_tests(promp prescient_promp prescient_io nlohmann_json::nlohmann_json prescient_test_alloc)
  prescient_tests(compensate prescient_compensate prescient_io prescient_test_alloc)
  prescient_tests(eval prescient_eval)
  prescient_tests(retarget prescient_retarget)
  prescient_tests(generate prescient_generate prescient_promp prescient_eval)
  prescient_tests(wbc prescient_wbc prescient_retarget PkgConfig::IPOPT prescient_test_alloc)
  prescient_tests(sim prescient_sim prescient_test_alloc)
  prescient_tests(video prescient_video)
  prescient_tests(net prescient_net Threads::Threads prescient_test_alloc)
  prescient_tests(mocap prescient_mocap)
  prescient_tests(runtime prescient_runtime)
  if(PRESCIENT_HAVE_LSTM)
    prescient_tests(lstm prescient_lstm)
  endif()
  # the CLI end to end, on the shipped data
  if(TARGET prescient_cli)
  add_test(NAME cli.help COMMAND prescient_cli --help)
  set(cli_dir "${CMAKE_CURRENT_BINARY_DIR}/cli_test")
  add_test(NAME cli.train COMMAND prescient_cli train "${PRESCIENT_DATA_DIR}/putaside_box" -o "${cli_dir}/model.json")
  set_tests_properties(cli.train PROPERTIES FIXTURES_SETUP cli_model)
  add_test(NAME cli.predict COMMAND prescient_cli predict -m "${cli_dir}/model.json"
           "${PRESCIENT_DATA_DIR}/putaside_box/p2.csv" --fraction 0.4 -o "${cli_dir}/prediction.csv")
  set_tests_properties(cli.predict PROPERTIES FIXTURES_REQUIRED cli_model PASS_REGULAR_EXPRESSION "task=putaside_box")
  add_test(NAME cli.predict_refuses_missing_model COMMAND prescient_cli predict -m "${cli_dir}/absent.json"
           "${PRESCIENT_DATA_DIR}/putaside_box/p2.csv")
  set_tests_properties(cli.predict_refuses_missing_model PROPERTIES WILL_FAIL TRUE)
  # issue 19: predict read every sibling of its input (tests/data/predict_siblings/corrupt.csv) and failed on a bad one
  add_test(NAME cli.predict_reads_only_its_input COMMAND prescient_cli predict -m "${cli_dir}/model.json"
           "${CMAKE_CURRENT_SOURCE_DIR}/tests/data/predict_siblings/motion.csv" -o "${cli_dir}/prediction_siblings.csv")
  set_tests_properties(cli.predict_reads_only_its_input PROPERTIES FIXTURES_REQUIRED cli_model
                       PASS_REGULAR_EXPRESSION "task=putaside_box" FAIL_REGULAR_EXPRESSION "corrupt.csv")
  # issue 19: option values out of their range are refused at parsing, naming the option (options.hpp's validators),
  # before any file is read or anything allocated
  set(cli_p2 "${PRESCIENT_DATA_DIR}/putaside_box/p2.csv")
  foreach(bad IN ITEMS "predict_horizon_1e7|predict|-m;${cli_dir}/model.json;${cli_p2};--horizon;1e7|--horizon"
                       "predict_horizon_1e9|predict|-m;${cli_dir}/model.json;${cli_p2};--horizon;1e9|--horizon"
                       "predict_observe_negative|predict|-m;${cli_dir}/model.json;${cli_p2};--observe;-5|--observe"
                       "train_rate_1e-300|train|${PRESCIENT_DATA_DIR}/putaside_box;--rate-hz;1e-300|--rate-hz"
                       "replay_jitter_negative|replay|-m;${cli_dir}/model.json;${cli_p2};--jitter;-1|--jitter"
                       "qp_solve_n_negative|qp-solve|${cli_dir}/qp_bad.jsonl;--generate;3;--n;-5|--n"
                       "eval_compensation_round_trip_negative|eval;compensation|--round-trip;-5|--round-trip"
                       "retarget_rate_1e-300|retarget|${cli_dir}/absent;-o;${cli_dir}/x;--rate-hz;1e-300|--rate-hz"
                       "operator_rate_half|operator|${cli_dir}/absent;--rate-hz;0.5|--rate-hz")
    string(REPLACE "|" ";" fields "${bad}")
    list(GET fields 0 name)
    list(GET fields -1 option)
    list(SUBLIST fields 1 -1 args)
    list(POP_BACK args)
    add_test(NAME cli.refuses_${name} COMMAND sh -c "\"$0\" \"$@\" 2>&1; echo exit=$?" $<TARGET_FILE:prescient_cli> ${args})
    set_tests_properties(cli.refuses_${name} PROPERTIES
                         PASS_REGULAR_EXPRESSION "${option}: .* is outside .*exit=[1-9]" FAIL_REGULAR_EXPRESSION "wrote")
  endforeach()
  add_test(NAME cli.eval_prediction COMMAND prescient_cli eval prediction "${PRESCIENT_DATA_DIR}/putaside_box"
           --json "${cli_dir}/prediction.json")
  set_tests_properties(cli.eval_prediction PROPERTIES PASS_REGULAR_EXPRESSION "right_hand")
  # the operator side end to end: a generated dataset in the Xsens layout, retargeted, then through eval
  # prediction and plot exactly like the real recordings (no special case)
  add_test(NAME cli.generate COMMAND prescient_cli generate --dataset goals --layout human --out "${cli_dir}/gen")
  set_tests_properties(cli.generate PROPERTIES FIXTURES_SETUP cli_gen PASS_REGULAR_EXPRESSION "goals/train/bottle_table")
  add_test(NAME cli.retarget COMMAND prescient_cli retarget "${cli_dir}/gen/goals/train/human" -o "${cli_dir}/ret")
  set_tests_properties(cli.retarget PROPERTIES FIXTURES_REQUIRED cli_gen FIXTURES_SETUP cli_ret
                       PASS_REGULAR_EXPRESSION "bottle_table/7.csv")
  # the robot in the loop on the Xsens recordings: retargeted first, then both references played through the
  # controller and MuJoCo (about 7 s in a release build)
  add_test(NAME cli.eval_compensation_on_robot COMMAND prescient_cli eval compensation --on-robot)
  set_tests_properties(cli.eval_compensation_on_robot PROPERTIES
                       PASS_REGULAR_EXPRESSION "retargeted to the robot first.*right_hand +cm +[0-9]+\\.[0-9]+ / ")
  add_test(NAME cli.eval_prediction_retargeted COMMAND prescient_cli eval prediction "${cli_dir}/ret" --table s1)
  set_tests_properties(cli.eval_prediction_retargeted PROPERTIES FIXTURES_REQUIRED cli_ret
                       PASS_REGULAR_EXPRESSION "signals fall from no obs to 1/2 motion")
  add_test(NAME cli.plot COMMAND prescient_cli plot "${cli_dir}/ret" -o "${cli_dir}/dataset.png")
  set_tests_properties(cli.plot PROPERTIES FIXTURES_REQUIRED cli_ret PASS_REGULAR_EXPRESSION "wrote .*7 motions")
  add_test(NAME cli.retarget_refuses_missing_input COMMAND prescient_cli retarget "${cli_dir}/absent" -o "${cli_dir}/x")
  set_tests_properties(cli.retarget_refuses_missing_input PROPERTIES WILL_FAIL TRUE)
  add_test(NAME cli.relay_help COMMAND prescient_cli relay --help)
  set_tests_properties(cli.relay_help PROPERTIES PASS_REGULAR_EXPRESSION "--tau-f")
  # ephemeral ports, nothing sent: starts, stops after 0.3 s, writes its report
  add_test(NAME cli.relay_runs COMMAND prescient_cli relay --to-robot 127.0.0.1:9 --duration 0.3 --quiet
           --outage 0.1:0.1 --report "${cli_dir}/relay.json")
  set_tests_properties(cli.relay_runs PROPERTIES PASS_REGULAR_EXPRESSION "forward_received=0")
  # the operator process: its flags, and a missing input refused with exit code 2, the file named, nothing written
  add_test(NAME cli.operator_help COMMAND prescient_cli operator --help)
  set_tests_properties(cli.operator_help PROPERTIES PASS_REGULAR_EXPRESSION "--jitter-buffer-s")
  add_test(NAME cli.operator_refuses_missing_input
           COMMAND sh -c "\"$<TARGET_FILE:prescient_cli>\" operator \"${cli_dir}/absent_motions\" --out \"${cli_dir}/op_absent\" --quiet 2>&1; echo exit=$?; if [ -e \"${cli_dir}/op_absent\" ]; then echo half-written; fi")
  set_tests_properties(cli.operator_refuses_missing_input PROPERTIES PASS_REGULAR_EXPRESSION "absent_motions.*exit=2"
                       FAIL_REGULAR_EXPRESSION "half-written")
  # Xsens MVN streams as every MVN version sends them (issue 14, docs/mocap.md): mocap-stream's mixed layout (the
  # legacy header, 28 joint-angle items, a finger part) into mocap-receive, every datagram taken and counted, and
  # into operator --mvn-listen, frames retargeted (only the joint angles it does not assemble refused); ephemeral ports
  add_test(NAME cli.mocap_receive_mixed_layouts COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/tests/mocap/cli_mixed_layouts.sh"
           receive "$<TARGET_FILE:prescient_cli>" "${PRESCIENT_DATA_DIR}" "${cli_dir}")
  set_tests_properties(cli.mocap_receive_mixed_layouts PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                       "datagrams=494.accepted=494.frames=206.frames_dropped=0.rejected=0.header_layouts=current,legacy.accepted_current_header=289.accepted_legacy_header=205.parts_after_frame=0.items_skipped=3772.items_skipped_prop-or-finger-segment=3280.items_skipped_other-body-joint=492.*time_code_first_ms=0.time_code_last_ms=3417")
  add_test(NAME cli.operator_mvn_listen_mixed_layouts COMMAND sh
           "${CMAKE_CURRENT_SOURCE_DIR}/tests/mocap/cli_mixed_layouts.sh" operator "$<TARGET_FILE:prescient_cli>"
           "${PRESCIENT_DATA_DIR}" "${cli_dir}")
  set_tests_properties(cli.operator_mvn_listen_mixed_layouts PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                       "\"live\":{\"accepted_by_header_layout\":{\"current\":[1-9][0-9]*,\"legacy\":[1-9][0-9]*},\"datagrams\":[0-9]+,\"datagrams_rejected\":[0-9]+,\"first_frame_s\":[0-9.e+-]+,\"frames\":[1-9][0-9]*,\"frames_dropped\":0,\"invalid_frames\":0,\"items_skipped\":{\"prop-or-finger-segment\":[1-9][0-9]*},\"listen\":\"127.0.0.1:[1-9][0-9]*\",\"parts_after_frame\":[1-9][0-9]*,\"rejected_by_reason\":{\"not-expected\":[1-9][0-9]*}}")
  add_test(NAME cli.robot_help COMMAND prescient_cli robot --help)
  set_tests_properties(cli.robot_help PROPERTIES PASS_REGULAR_EXPRESSION "--hold-after")
  add_test(NAME cli.robot_refuses_missing_library
           COMMAND prescient_cli robot --library "${cli_dir}/absent_library.json" --out "${cli_dir}/robot_absent")
  set_tests_properties(cli.robot_refuses_missing_library PROPERTIES WILL_FAIL TRUE)
  add_test(NAME cli.demo_help COMMAND prescient_cli demo --help)
  set_tests_properties(cli.demo_help PROPERTIES PASS_REGULAR_EXPRESSION "report.html")
  # the whole system end to end, small: one generated motion, compensated and delayed, three processes each
  # through the relay, video on; the report must exist and hold both sessions' figures
  add_test(NAME cli.demo_one_motion
           COMMAND sh -c "\"$<TARGET_FILE:prescient_cli>\" demo --motions box_pick_mid/1 --no-putaside --no-fault --base-port 47300 --out \"${cli_dir}/demo\" && grep -c 'ratio_after' \"${cli_dir}/demo/report.json\" && test -s \"${cli_dir}/demo/report.html\" && test -s \"${cli_dir}/demo/generated/compensated/operator_view.webm\" && echo demo-ok")
  set_tests_properties(cli.demo_one_motion PROPERTIES PASS_REGULAR_EXPRESSION "demo-ok" TIMEOUT 300 LABELS e2e)
  add_test(NAME cli.clock_sync_help COMMAND prescient_cli clock-sync --help)
  set_tests_properties(cli.clock_sync_help PROPERTIES PASS_REGULAR_EXPRESSION "--drift-ppm")
  add_test(NAME cli.relay_refuses_bad_outage COMMAND prescient_cli relay --to-robot 127.0.0.1:9 --outage 3)
  set_tests_properties(cli.relay_refuses_bad_outage PROPERTIES WILL_FAIL TRUE)
  # address options refused with the option's name (one parser for every subcommand, options.hpp)
  add_test(NAME cli.relay_refuses_port_zero COMMAND prescient_cli relay --to-robot 127.0.0.1:0)
  set_tests_properties(cli.relay_refuses_port_zero PROPERTIES
                       PASS_REGULAR_EXPRESSION "--to-robot: expected an IPv4 address and port a.b.c.d:PORT \\(port 1..65535\\)")
  add_test(NAME cli.robot_refuses_bad_listen COMMAND prescient_cli robot --listen 127.0.0.1:99999
           --train "${PRESCIENT_DATA_DIR}/generated/multiple_tasks/train/robot")
  set_tests_properties(cli.robot_refuses_bad_listen PROPERTIES
                       PASS_REGULAR_EXPRESSION "--listen: expected an IPv4 address and port a.b.c.d:PORT, got .127.0.0.1:99999.")
  # the whole-body controller on the MuJoCo robot: a 4.5 s generated motion, its QPs re-solved by qp-solve
  add_test(NAME cli.sim COMMAND prescient_cli sim
           --references "${PRESCIENT_DATA_DIR}/generated/multiple_tasks/test/robot/box_place_container/p1.csv"
           --out "${cli_dir}/sim" --dump-qp "${cli_dir}/sim/qp.jsonl")
  set_tests_properties(cli.sim PROPERTIES FIXTURES_SETUP cli_sim PASS_REGULAR_EXPRESSION "box_place_container/1 .* no ")
  add_test(NAME cli.sim_qp_resolve COMMAND prescient_cli qp-solve "${cli_dir}/sim/qp.jsonl")
  set_tests_properties(cli.sim_qp_resolve PROPERTIES FIXTURES_REQUIRED cli_sim
                       PASS_REGULAR_EXPRESSION "max \\|x - x_file\\| warm: ([0-9.]+e-(0[89]|1[0-9])|0\\.000e\\+00)")
  add_test(NAME cli.sim_refuses_missing_reference COMMAND prescient_cli sim --references "${cli_dir}/absent.csv"
           --out "${cli_dir}/sim_absent")
  set_tests_properties(cli.sim_refuses_missing_reference PROPERTIES WILL_FAIL TRUE)
  # issue 19: a gap of 1e5 s in a reference made sim allocate until it died, leaving an empty output folder
  add_test(NAME cli.sim_refuses_a_gap_of_1e5_s
           COMMAND sh -c "\"$<TARGET_FILE:prescient_cli>\" sim --references \"${CMAKE_CURRENT_SOURCE_DIR}/tests/data/ref_gap_1e5s.csv\" --out \"${cli_dir}/sim_gap\" 2>&1; echo exit=$?; if [ -e \"${cli_dir}/sim_gap\" ]; then echo half-written; fi")
  set_tests_properties(cli.sim_refuses_a_gap_of_1e5_s PROPERTIES
                       PASS_REGULAR_EXPRESSION "ref_gap_1e5s.csv:4:1: .*more than a motion's 3600 s.*exit=[1-9]"
                       FAIL_REGULAR_EXPRESSION "half-written")
  if(PRESCIENT_HAVE_LSTM)
    # a tiny configuration of Figs. S6-S7 (1 s horizon, 2 seeds, 3 epochs) on PutasideBox
    add_test(NAME cli.eval_lstm COMMAND prescient_cli eval lstm --dataset "${PRESCIENT_DATA_DIR}/putaside_box"
             --horizon 1 --seeds 2 --epochs 3 --json "${cli_dir}/lstm.json")
    set_tests_properties(cli.eval_lstm PROPERTIES PASS_REGULAR_EXPRESSION "Mann-Whitney")
  else()
    add_test(NAME cli.eval_lstm_absent COMMAND prescient_cli eval lstm)
    set_tests_properties(cli.eval_lstm_absent PROPERTIES PASS_REGULAR_EXPRESSION "has no LSTM")
  endif()
  endif()  # TARGET prescient_cli
endif()
