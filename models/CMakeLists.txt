# models: the rig's MJCF (bacsim_rig.xml, the hand-held rig in front of the tag screen) and the
# default board texture it shows. Copied into the build tree's share/bacsim/models at configure
# time and installed to <prefix>/share/bacsim/models: the simulator finds them relative to its
# executable (sim/include/bacsim/sim/rig_model.h, ModelsDir).
set(BACSIM_MODEL_FILES bacsim_rig.xml tag_board.png)
foreach(f ${BACSIM_MODEL_FILES})
  configure_file(${f} ${PROJECT_BINARY_DIR}/share/bacsim/models/${f} COPYONLY)
endforeach()
install(FILES ${BACSIM_MODEL_FILES} DESTINATION ${CMAKE_INSTALL_DATADIR}/bacsim/models)
