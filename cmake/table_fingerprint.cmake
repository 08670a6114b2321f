# cmake -P: writes OUTPUT, a header defining VOLSAMPLE_TABLE_FINGERPRINT, the
# SHA-256 of EXTRA and of the files in FILES (;-separated): the sources that compute the
# Eq. 1 tables, so that the on-disk table cache (src/filters/table_cache.h)
# never serves a table computed by other code. Rewritten only when it changes.
set(all "")
foreach(f ${FILES})
  file(READ ${f} text HEX)
  get_filename_component(name ${f} NAME)
  string(APPEND all "${name}:${text};")
endforeach()
string(SHA256 hash "${EXTRA};${all}")
set(text "#pragma once\n#define VOLSAMPLE_TABLE_FINGERPRINT \"${hash}\"\n")
if(EXISTS ${OUTPUT})
  file(READ ${OUTPUT} old)
  if(old STREQUAL text)
    return()
  endif()
endif()
file(WRITE ${OUTPUT} "${text}")
