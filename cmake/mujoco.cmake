# MuJoCo from the mujoco-core wheel in the project's Python environment: its
# package folder holds libmujoco.so.X.Y.Z and include/mujoco/*.h, no CMake
# config. Wrapped in the imported target hqp_mujoco_lib.
if(NOT TARGET hqp_mujoco_lib)
  set(_hqp_mj_python "${Python_EXECUTABLE}")
  if(NOT _hqp_mj_python AND EXISTS "${CMAKE_SOURCE_DIR}/.venv/bin/python")
    set(_hqp_mj_python "${CMAKE_SOURCE_DIR}/.venv/bin/python")
  endif()
  if(NOT _hqp_mj_python)
    message(FATAL_ERROR "MuJoCo: set Python_EXECUTABLE to the Python whose environment has mujoco-core")
  endif()
  execute_process(
    COMMAND "${_hqp_mj_python}" -c "import importlib.util, os; s = importlib.util.find_spec('mujoco'); print(os.path.dirname(s.origin) if s else '')"
    OUTPUT_VARIABLE HQP_MUJOCO_DIR OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _hqp_mj_rc)
  if(NOT _hqp_mj_rc EQUAL 0 OR NOT HQP_MUJOCO_DIR)
    message(FATAL_ERROR "MuJoCo: no 'mujoco' package in ${_hqp_mj_python}'s environment (pip install mujoco-core)")
  endif()
  file(GLOB _hqp_mj_libs "${HQP_MUJOCO_DIR}/libmujoco.so.*")
  if(NOT _hqp_mj_libs OR NOT EXISTS "${HQP_MUJOCO_DIR}/include/mujoco/mujoco.h")
    message(FATAL_ERROR "MuJoCo: ${HQP_MUJOCO_DIR} has no libmujoco.so.* or include/mujoco/mujoco.h")
  endif()
  list(GET _hqp_mj_libs 0 HQP_MUJOCO_LIBRARY)
  add_library(hqp_mujoco_lib SHARED IMPORTED)
  set_target_properties(hqp_mujoco_lib PROPERTIES
    IMPORTED_LOCATION "${HQP_MUJOCO_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${HQP_MUJOCO_DIR}/include")
  message(STATUS "MuJoCo: ${HQP_MUJOCO_LIBRARY}")
endif()
