# meshmatch core library (included from the top-level CMakeLists.txt).
# Public headers: include/meshmatch/<area>/*.h; sources mirror them under src/<area>/.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(meshmatch_core STATIC
  # ensemble
  src/ensemble/ensemble.cpp
  src/ensemble/ensemble_optimization.cpp
  src/ensemble/map_synchronization.cpp
  src/ensemble/part_ensemble.cpp
  src/ensemble/part_synthesis.cpp
  src/ensemble/shape_model.cpp
  src/ensemble/surface_projection.cpp
  # geodesic
  src/geodesic/exact_geodesic.cpp
  src/geodesic/geodesic_bounds.cpp
  src/geodesic/geodesic_distance.cpp
  src/geodesic/geodesic_trilateration.cpp
  src/geodesic/heat_geodesic.cpp
  # io
  src/io/gltf_io.cpp
  src/io/mesh_io.cpp
  src/io/part_model_io.cpp
  src/io/obj_io.cpp
  src/io/off_io.cpp
  src/io/ply_io.cpp
  src/io/qaplib_io.cpp
  # maps
  src/maps/map_evaluation.cpp
  src/maps/map_orientation.cpp
  src/maps/map_refinement.cpp
  src/maps/map_upsampling.cpp
  src/maps/orientation_functions.cpp
  # matcher
  src/matcher/hypothesis_selection.cpp
  src/matcher/match_batch.cpp
  src/matcher/matcher.cpp
  src/matcher/matcher_final.cpp
  src/matcher/matcher_prepare.cpp
  src/matcher/matcher_publish.cpp
  src/matcher/shape_qap.cpp
  # mesh
  src/mesh/face_orientation.cpp
  src/mesh/mesh_components.cpp
  src/mesh/mesh_report.cpp
  src/mesh/mesh_simplify.cpp
  src/mesh/part_segmentation.cpp
  src/mesh/mesh_topology.cpp
  src/mesh/point_cloud_mesh.cpp
  src/mesh/surface_sampling.cpp
  src/mesh/vertex_rings.cpp
  src/mesh/weld.cpp
  # operators
  src/operators/intrinsic_triangulation.cpp
  src/operators/laplacian.cpp
  src/operators/mean_curvature.cpp
  src/operators/point_cloud_laplacian.cpp
  # qap
  src/qap/lap.cpp
  src/qap/qap_problem.cpp
  src/qap/qap_relaxation.cpp
  src/qap/qap_rounding.cpp
  src/qap/qap_search.cpp
  # spectral
  src/spectral/green_alignment.cpp
  src/spectral/green_embedding.cpp
  src/spectral/shape_descriptors.cpp
  src/spectral/spectral_shape.cpp
  src/spectral/spectrum.cpp
  # util
  src/util/memory_estimate.cpp
  src/util/profile.cpp)
add_library(meshmatch::core ALIAS meshmatch_core)
# The exact geodesics' square roots need no errno (their arguments are never negative, and no
# caller reads errno): without the check GCC inlines sqrtsd alone. The same distances bit for bit,
# ~4 % less time per field natively (bench/README "Speed"); clang's WASM target has no errno
# for them already.
set_source_files_properties(src/geodesic/exact_geodesic.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
set_target_properties(meshmatch_core PROPERTIES EXPORT_NAME core)
target_include_directories(meshmatch_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Header-only dependencies: in the build a folder of symlinks (emcc must not see /usr/include);
# an installed tree finds Eigen through its CMake package (meshmatchConfig.cmake).
target_include_directories(meshmatch_core SYSTEM PUBLIC $<BUILD_INTERFACE:${MESHMATCH_DEP_DIR}>)
target_compile_definitions(meshmatch_core PUBLIC EIGEN_MPL2_ONLY)

if(NOT EMSCRIPTEN)
  find_package(Threads REQUIRED)
  target_link_libraries(meshmatch_core PUBLIC Threads::Threads $<INSTALL_INTERFACE:Eigen3::Eigen>)

  set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/meshmatch)
  install(TARGETS meshmatch_core EXPORT meshmatchTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/meshmatch DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT meshmatchTargets NAMESPACE meshmatch:: DESTINATION ${config_dir})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/meshmatchConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/meshmatchConfig.cmake INSTALL_DESTINATION ${config_dir})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/meshmatchConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/meshmatchConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/meshmatchConfigVersion.cmake DESTINATION ${config_dir})
endif()
