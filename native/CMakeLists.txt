# The C tree's own build, no Python needed (native/README.md):
#   cmake -S native -B build && cmake --build build
# makes the compiled steps' library (build/twolink_native.so) and both standalone FMUs' binaries for FMI 2.0 and
# 3.0 (build/fmi2/TwoLinkPlant.so, build/fmi3/FLMPCController.so, ...). The files and flags come from
# native/sources, the list `twolink build` reads too; the FMUs' generated headers from native/generated/.
cmake_minimum_required(VERSION 3.15)
project(twolink_native C)

set(FMI_HEADERS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fmi-headers" CACHE PATH
    "The folder of the FMI 2.0 and 3.0 headers (fmi2Functions.h, fmi3Functions.h and the headers they include)")
if(NOT EXISTS "${FMI_HEADERS_DIR}/fmi2Functions.h" OR NOT EXISTS "${FMI_HEADERS_DIR}/fmi3Functions.h")
    message(FATAL_ERROR "FMI_HEADERS_DIR = ${FMI_HEADERS_DIR}: no fmi2Functions.h and fmi3Functions.h there")
endif()

# native/sources: "NAME word word ..." per line, '#' comments -> the list LIST_<NAME>.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/sources" source_lines)
foreach(line IN LISTS source_lines)
    string(REGEX REPLACE "#.*" "" line "${line}")
    string(STRIP "${line}" line)
    if(line)
        string(REGEX REPLACE "[ \t]+" ";" words "${line}")
        list(GET words 0 name)
        list(REMOVE_AT words 0)
        set(LIST_${name} ${words})
    endif()
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/sources")

function(in_native out)
    list(TRANSFORM ARGN PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/" OUTPUT_VARIABLE files)
    set(${out} ${files} PARENT_SCOPE)
endfunction()

# A shared library with native/sources' FLAGS (and its further flag lists), without the "lib" prefix.
function(twolink_library target output_name)
    cmake_parse_arguments(ARG "" "" "SOURCES;FLAG_LISTS" ${ARGN})
    add_library(${target} SHARED ${ARG_SOURCES})
    set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME ${output_name})
    if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
        set(flags ${LIST_FLAGS})
        foreach(flag_list IN LISTS ARG_FLAG_LISTS)
            list(APPEND flags ${LIST_${flag_list}})
        endforeach()
        target_compile_options(${target} PRIVATE ${flags})
    endif()
    if(NOT WIN32)
        target_link_libraries(${target} PRIVATE m)
    endif()
endfunction()

in_native(native_sources ${LIST_NATIVE})
twolink_library(twolink_native twolink_native SOURCES ${native_sources})

foreach(version 2 3)
    in_native(glue_sources ${LIST_FMI${version}})
    foreach(model TwoLinkPlant FLMPCController)
        in_native(model_sources ${LIST_${model}})
        set(target ${model}_fmi${version})
        twolink_library(${target} ${model} SOURCES ${glue_sources} ${model_sources} FLAG_LISTS FMU_FLAGS)
        target_compile_definitions(${target} PRIVATE FMI_VERSION=${version})
        target_include_directories(${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/generated/${model}"
                                   "${CMAKE_CURRENT_SOURCE_DIR}" "${FMI_HEADERS_DIR}")
        set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fmi${version}"
                              RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fmi${version}")
    endforeach()
endforeach()
