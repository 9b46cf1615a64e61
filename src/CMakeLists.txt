# Module graph (data flows read -> check -> map -> measure -> write). Each module is one
# static library; a module whose folder has no sources yet is skipped.
brenier_add_module(core      DEPS Eigen3::Eigen)
brenier_add_module(mesh      DEPS brenier_core)
brenier_add_module(geometry  DEPS brenier_mesh)
brenier_add_module(io        DEPS brenier_mesh)
brenier_add_module(check     DEPS brenier_geometry nlohmann_json::nlohmann_json PRIVATE_DEPS CGAL::CGAL)
brenier_add_module(solve     DEPS brenier_core PRIVATE_DEPS CHOLMOD::CHOLMOD TBB::tbb)
brenier_add_module(metrics   DEPS brenier_geometry nlohmann_json::nlohmann_json)
brenier_add_module(ot        DEPS brenier_solve brenier_geometry PRIVATE_DEPS CGAL::CGAL TBB::tbb)
brenier_add_module(conformal DEPS brenier_solve brenier_geometry brenier_metrics nlohmann_json::nlohmann_json PRIVATE_DEPS TBB::tbb)
brenier_add_module(untangle DEPS brenier_core PRIVATE_DEPS TBB::tbb)
brenier_add_module(param DEPS brenier_conformal brenier_ot brenier_untangle brenier_metrics brenier_geometry brenier_mesh)
brenier_add_module(volume DEPS nlohmann_json::nlohmann_json brenier_conformal brenier_param brenier_solve brenier_geometry brenier_mesh brenier_io brenier_check brenier_ot brenier_render brenier_untangle PRIVATE_DEPS TBB::tbb)
brenier_add_module(render    DEPS brenier_metrics brenier_io PRIVATE_DEPS PNG::PNG)

# brenier::brenier: everything that exists.
get_property(_mods GLOBAL PROPERTY BRENIER_MODULES)
add_library(brenier_all INTERFACE)
add_library(brenier::brenier ALIAS brenier_all)
target_link_libraries(brenier_all INTERFACE ${_mods})
