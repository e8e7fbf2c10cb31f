# The annex tables and the skeleton structure are data files, compiled into the library so that
# the binary needs nothing at run time.
set(HANIM_DATA annex.tsv joints.tsv sites.tsv errata.tsv)
set(HANIM_DATA_CC ${CMAKE_CURRENT_BINARY_DIR}/hanim_data.cc)
set(HANIM_DATA_PATHS "")
foreach(f ${HANIM_DATA})
  list(APPEND HANIM_DATA_PATHS ${CMAKE_CURRENT_SOURCE_DIR}/data/${f})
endforeach()
add_custom_command(
  OUTPUT ${HANIM_DATA_CC}
  COMMAND ${CMAKE_COMMAND} -DOUT=${HANIM_DATA_CC} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/data
          "-DNAMES=${HANIM_DATA}" -P ${CMAKE_CURRENT_SOURCE_DIR}/data/embed.cmake
  VERBATIM
  DEPENDS ${HANIM_DATA_PATHS} ${CMAKE_CURRENT_SOURCE_DIR}/data/embed.cmake
  COMMENT "Embedding the H-Anim tables")

add_library(hanimcap_hanim
  annex.cc
  skeleton.cc
  body.cc
  rotation.cc
  motion.cc
  builtin_motions.cc
  validate.cc
  x3d_writer.cc
  vrml_writer.cc
  scene_geometry.cc
  bvh.cc
  motion_json.cc
  markers.cc
  default_markers.cc
  subject.cc
  ${HANIM_DATA_CC})
target_include_directories(hanimcap_hanim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(hanimcap_hanim PUBLIC hanimcap_util Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
