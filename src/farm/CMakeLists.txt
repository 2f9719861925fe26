# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
# gkshot: the farm front end, a Python package (src/farm/gkshot) run by a
# launcher in bin/ with the Python of .venv-farm/ (scripts/farm/ensure-venv).
set(GK_FARM_PYTHON "${PROJECT_SOURCE_DIR}/.venv-farm/bin/python" CACHE FILEPATH
    "Python with dask and distributed for gkshot (scripts/farm/ensure-venv makes it)")
set(GK_FARM_PACKAGE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
configure_file(gkshot.in ${PROJECT_BINARY_DIR}/bin/gkshot @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
                                GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

# Installed: the package under lib/gkdenoise/python, found from bin/.
set(GK_FARM_PACKAGE_DIR "$here/../${CMAKE_INSTALL_LIBDIR}/gkdenoise/python")
configure_file(gkshot.in ${CMAKE_CURRENT_BINARY_DIR}/gkshot.installed @ONLY)
install(PROGRAMS ${CMAKE_CURRENT_BINARY_DIR}/gkshot.installed DESTINATION
        ${CMAKE_INSTALL_BINDIR} RENAME gkshot)
install(DIRECTORY gkshot DESTINATION ${CMAKE_INSTALL_LIBDIR}/gkdenoise/python
        PATTERN __pycache__ EXCLUDE)
