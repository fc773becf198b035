# tests/layering -- the include table LAYERS (repository root) as a test:
# every #include "..." of every .c/.h/.cu/.inc must be one the table allows;
# a failure names the file, the line and the rule.
add_test(NAME layering COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS "fast;layering" TIMEOUT 60)
