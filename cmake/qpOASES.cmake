# The cmeel-qpoases wheel ships a qpOASESConfig.cmake that defines variables
# (qpOASES_INCLUDE_DIR, qpOASES_LIBRARY) but no imported target. Wrap them in one.
if(NOT TARGET hqp_qpoases)
  find_package(qpOASES REQUIRED)
  add_library(hqp_qpoases INTERFACE IMPORTED)
  set_target_properties(hqp_qpoases PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${qpOASES_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${qpOASES_LIBRARY}")
endif()
