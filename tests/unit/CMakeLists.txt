# Unit tests (gtest), one section per area; keep each section self-contained.

# --- deployment format, parser/resolver and `pliant check` (tools/pliant) -----------------
if(TARGET pliant_deployment)
  pliant_add_gtest(deployment_test
    SOURCES deployment_test.cpp
    DEPS pliant_deployment
    LABELS unit tools
    TIMEOUT 30)
  if(TARGET deployment_test)
    # CheckCommand.* runs the real `pliant check`.
    add_dependencies(deployment_test pliant)
  endif()
endif()
