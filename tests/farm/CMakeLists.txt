# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# gkshot on a Dask cluster of its own on 127.0.0.1 and as an OpenJD job
# (test_farm.py). Needs the farm venv (scripts/farm/ensure-venv; scripts/test
# makes it): without it the test fails and says so.
add_test(NAME farm
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_farm_tests.sh ${GK_FARM_PYTHON}
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_farm.py)
set_tests_properties(farm PROPERTIES
    ENVIRONMENT "GKSHOT_BIN=$<TARGET_FILE_DIR:gkrender>;PYTHONPATH=${PROJECT_SOURCE_DIR}/src/farm"
    TIMEOUT 900)
