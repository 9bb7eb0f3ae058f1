# Helpers shared by the top-level CMakeLists.txt.
set(DEPAL_WARNINGS -Wall -Wextra -Wpedantic -Werror)

# One static library per layer: src/<layer>/*.cpp, public headers in include/depal/<layer>/.
function(depal_layer name)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  if(NOT srcs)  # a layer with headers only so far
    add_library(depal_${name} INTERFACE)
    target_include_directories(depal_${name} INTERFACE ${CMAKE_SOURCE_DIR}/include)
    target_link_libraries(depal_${name} INTERFACE ${ARGN})
    add_library(depal::${name} ALIAS depal_${name})
    return()
  endif()
  add_library(depal_${name} STATIC ${srcs})
  add_library(depal::${name} ALIAS depal_${name})
  target_include_directories(depal_${name} PUBLIC ${CMAKE_SOURCE_DIR}/include)
  target_link_libraries(depal_${name} PUBLIC ${ARGN})
  target_compile_options(depal_${name} PRIVATE ${DEPAL_WARNINGS})
endfunction()

# One GoogleTest executable per layer: tests/<layer>/test_*.cpp (one file per module).
function(depal_test_suite layer)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${layer}/test_*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(depal_tests_${layer} ${srcs})
  target_include_directories(depal_tests_${layer} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(depal_tests_${layer} PRIVATE depal::interfaces GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_options(depal_tests_${layer} PRIVATE ${DEPAL_WARNINGS})
  target_compile_definitions(depal_tests_${layer} PRIVATE
    DEPAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    DEPAL_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
    DEPAL_CLI_PATH="$<TARGET_FILE:depal>")
  add_dependencies(depal_tests_${layer} depal)
  gtest_discover_tests(depal_tests_${layer} DISCOVERY_TIMEOUT 120
    PROPERTIES TIMEOUT 600)
endfunction()
