# one folder of tests per module, mirroring src/
foreach(module IN LISTS RB_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND TARGET rb_${module})
    add_subdirectory(${module})
  endif()
endforeach()
