# pz_warnings: an interface target carrying the project's warning flags and
# the sanitizer options; every project target links it PRIVATE.
add_library(pz_warnings INTERFACE)
target_compile_options(pz_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wconversion -Wno-sign-conversion>
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic>)
if(PIEZOSHELL_WERROR)
  target_compile_options(pz_warnings INTERFACE -Werror)
endif()
if(PIEZOSHELL_SANITIZE)
  # Sanitizers apply to every target of the build (libraries, tests, the
  # command), so they are set globally here rather than per target.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
