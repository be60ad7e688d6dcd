# Included after project() of every CMake package that setup.sh builds on the PyPI wheels of
# ROS 2 (colcon --cmake-args -DCMAKE_PROJECT_INCLUDE=<this file>); never on a sourced ROS 2.
#
# The wheels' exported <pkg>__rosidl_generator_py targets name the Python and numpy header
# folders of the manylinux container that built them (/opt/python/cp3XX-cp3XX/...). CMake
# refuses to generate a target that uses an imported target with a missing include folder,
# so at the end of the configure step every such path of an imported target is replaced by
# the headers of the Python this build uses (the .venv's). Nothing outside the build is
# touched; a missing path of any other kind is left for CMake to report.
cmake_minimum_required(VERSION 3.21)  # IMPORTED_TARGETS, cmake_language(DEFER)

function(amos_wheel_include_dirs)
  get_directory_property(targets DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}" IMPORTED_TARGETS)
  set(python_include "")
  set(numpy_include "")
  foreach(target IN LISTS targets)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs)
      continue()
    endif()
    set(fixed "")
    set(changed FALSE)
    foreach(dir IN LISTS dirs)
      if(IS_ABSOLUTE "${dir}" AND NOT EXISTS "${dir}")
        if(NOT python_include)
          find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
          set(python_include "${Python3_INCLUDE_DIRS}")
          set(numpy_include "${Python3_NumPy_INCLUDE_DIRS}")
        endif()
        if(dir MATCHES "/include/python3\\.[0-9]+$")
          set(dir "${python_include}")
          set(changed TRUE)
        elseif(dir MATCHES "/site-packages/numpy/(_core|core)/include$")
          set(dir "${numpy_include}")
          set(changed TRUE)
        endif()
      endif()
      list(APPEND fixed "${dir}")
    endforeach()
    if(changed)
      list(REMOVE_DUPLICATES fixed)
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
    endif()
  endforeach()
endfunction()

# Only the top-level project: its directory holds the targets that find_package() imported.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL amos_wheel_include_dirs)
endif()
