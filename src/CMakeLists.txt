# SPDX-License-Identifier: GPL-3.0-or-later
# The core: one static library per area, aggregated as morepucks::core. No Qt anywhere below here.
set(MOREPUCKS_CORE_AREAS model log control sim vision comm app study)
set(MOREPUCKS_CORE_TARGETS "")
foreach(area IN LISTS MOREPUCKS_CORE_AREAS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
    list(APPEND MOREPUCKS_CORE_TARGETS morepucks_${area})
  endif()
endforeach()

add_library(morepucks_core INTERFACE)
add_library(morepucks::core ALIAS morepucks_core)
target_link_libraries(morepucks_core INTERFACE ${MOREPUCKS_CORE_TARGETS})
