target_sources(eddy_sim PRIVATE vorticity_rate.cpp)
