# Sources are listed by hand in each CMakeLists.txt, so that a build is what the lists say and a review sees
# every file that joins it. accelid_check_listed() guards the lists: a source file in the folder that no list
# names stops the configuration with its name (a forgotten test would otherwise never be built or run).
#
#   accelid_check_listed(<folder> <glob relative to folder> <listed files relative to folder>...)
function(accelid_check_listed folder pattern)
  file(GLOB_RECURSE present RELATIVE ${folder} ${folder}/${pattern})
  set(listed ${ARGN})
  list(REMOVE_ITEM present ${listed})
  if(present)
    list(JOIN present ", " names)
    message(FATAL_ERROR "${folder}: not in its CMakeLists.txt source list: ${names}")
  endif()
  foreach(file IN LISTS listed)
    if(NOT EXISTS ${folder}/${file})
      message(FATAL_ERROR "${folder}: listed but missing: ${file}")
    endif()
  endforeach()
endfunction()
