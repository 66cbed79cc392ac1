# crownprep_set_warnings(target): -Wall -Wextra and friends, -Werror when asked.
function(crownprep_set_warnings target)
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor
        -Wcast-align -Woverloaded-virtual -Wimplicit-fallthrough
        # GCC 12 reports false -Wrestrict positives inside std::string concatenation (GCC PR 105651).
        $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>
        # GCC's -fsanitize instrumentation makes -Wmaybe-uninitialized fire inside libstdc++
        # (std::construct_at on Eigen types); the plain build keeps the warning.
        $<$<AND:$<CXX_COMPILER_ID:GNU>,$<BOOL:${CROWNPREP_SANITIZE}>>:-Wno-maybe-uninitialized>)
    if(CROWNPREP_WARNINGS_AS_ERRORS)
        target_compile_options(${target} PRIVATE -Werror)
    endif()
endfunction()
