# cmake -DACCELID=<exe> -DHELP2MAN=<help2man> -DOUTPUT=<accelid.1> -DWORK=<dir> -P man_page.cmake
# The man page accelid(1): help2man reads `accelid --help` and `--version`; every sub-command's `--help` is
# added as a section of its own (the sub-command list is read from the top-level help, so a new sub-command
# shows up without editing this file), with the exit codes.
foreach(var ACCELID HELP2MAN OUTPUT WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "man_page.cmake: -D${var}=... is required")
  endif()
endforeach()

execute_process(COMMAND ${ACCELID} --help OUTPUT_VARIABLE top RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "man_page.cmake: `${ACCELID} --help` failed (${rc})")
endif()
string(REGEX MATCH "[Ss][Uu][Bb][Cc][Oo][Mm][Mm][Aa][Nn][Dd][Ss]:\n(.*)" listing "${top}")
string(REGEX MATCHALL "\n  [a-z][a-z0-9-]*" names "\n${CMAKE_MATCH_1}")

# Help text as roff: backslashes escaped, a leading '.' or '\'' kept literal, no filling.
function(as_roff text out)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "\n([.'])" "\n\\\\&\\1" text "\n${text}")
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

set(include "[DESCRIPTION]
.B accelid
estimates alpha_P (the equilibrium reading, proportional to the linear acceleration) and the oscillation
amplitudes alpha_C, alpha_S of an oscillating sensitive element from angle samples, sample by sample: a
Kalman filter (kalman), sliding least squares (lsq), an ADALINE network (adaline) and a self-calibrating
estimator that identifies w0 and xi (adaptive). It also simulates records, evaluates the estimators against
the Cramer-Rao bound and draws an estimate (plot). Every sub-command takes --help and --version.

[COMMANDS]
")
foreach(entry IN LISTS names)
  string(STRIP "${entry}" name)
  execute_process(COMMAND ${ACCELID} ${name} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "man_page.cmake: `${ACCELID} ${name} --help` failed (${rc})")
  endif()
  string(REPLACE "${ACCELID}" "accelid" help "${help}")  # the build tree's path is no part of the page
  as_roff("${help}" help)
  string(APPEND include ".SS \"accelid ${name}\"\n.nf${help}\n.fi\n")
endforeach()
# The examples are cmake/man_examples.sh, which scripts/check-docs runs like the docs' shell blocks.
file(READ ${CMAKE_CURRENT_LIST_DIR}/man_examples.sh examples)
as_roff("${examples}" examples)
string(APPEND include "
[EXAMPLES]
.nf${examples}
.fi

[EXIT STATUS]
.TP
0
success (also when the reader of the output goes away)
.TP
1
bad input data: the message names the file and line (and column)
.TP
2
bad usage or parameter: the message names the flag or key and the valid range
.TP
3
a file cannot be opened or written (for `plot`: also gnuplot missing or failing)
.TP
130
`estimate` stopped by SIGINT after writing and flushing a row for every row it had read

[SEE ALSO]
The documentation in the source tree: README.md and docs/ (docs/plot.md for `accelid plot`,
docs/python-install.md for the Python package).
")
file(MAKE_DIRECTORY ${WORK})
file(WRITE ${WORK}/accelid.h2m "${include}")
execute_process(COMMAND ${HELP2MAN} --no-info --no-discard-stderr
    "--name=high-precision linear acceleration from an oscillating sensitive element"
    --section=1 --include=${WORK}/accelid.h2m --output=${OUTPUT} ${ACCELID}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "man_page.cmake: help2man failed (${rc})")
endif()
