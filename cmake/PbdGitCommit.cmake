# Run at build time (cmake -P): writes OUTPUT from TEMPLATE with PBD_VERSION and the checkout's
# git commit (PBD_GIT_COMMIT: 12 hex digits, "-dirty" when tracked files differ from it,
# "unknown" outside a git checkout, e.g. a source tarball). configure_file() rewrites OUTPUT only
# when the text changes, so a build at the same commit recompiles nothing.
#   -DSOURCE_DIR=<checkout> -DPBD_VERSION=<x.y.z> -DTEMPLATE=<file.in> -DOUTPUT=<file> [-DGIT=<git>]
set(PBD_GIT_COMMIT "unknown")
if(NOT GIT)
  find_program(GIT git)
endif()
if(GIT)
  execute_process(COMMAND ${GIT} -C ${SOURCE_DIR} rev-parse --short=12 HEAD
                  OUTPUT_VARIABLE _commit RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_rc EQUAL 0 AND _commit)
    set(PBD_GIT_COMMIT ${_commit})
    execute_process(COMMAND ${GIT} -C ${SOURCE_DIR} status --porcelain --untracked-files=no
                    OUTPUT_VARIABLE _changes RESULT_VARIABLE _rc ERROR_QUIET)
    if(_rc EQUAL 0 AND NOT _changes STREQUAL "")
      string(APPEND PBD_GIT_COMMIT "-dirty")
    endif()
  endif()
endif()
configure_file(${TEMPLATE} ${OUTPUT} @ONLY)
