cmake_minimum_required(VERSION 3.25)
project(replanbench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# a compiler cache, where one is installed, makes rebuilds and extra work trees cheap
find_program(RB_CCACHE ccache)
if(RB_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${RB_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${RB_CCACHE})
endif()

option(RB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(RB_BUILD_BENCH "Build the Google Benchmark programs" ON)

# warnings for our own targets (house style: -Wall -Wextra -Wpedantic clean)
set(RB_WARNINGS -Wall -Wextra -Wpedantic)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RbDependencies)
include(RbModule)

# modules, in dependency order; each one is src/<module> with its own CMakeLists.txt
set(RB_MODULES common sim render robot grasp plan skills vlm loop env store report ablate video cli)
foreach(module IN LISTS RB_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
  endif()
endforeach()

# cmake --install build --prefix P: P/bin/replanbench and its data in P/share/replanbench, where
# the installed binary finds them (common/provenance.h, SourceRoot)
install(FILES models/cell.xml models/cell_objects.xml models/keyframes.xml models/nextage.xml
              models/robotiq_2f140.xml
        DESTINATION share/replanbench/models)
install(DIRECTORY prompts configs scenarios grids DESTINATION share/replanbench)

if(RB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(RB_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
