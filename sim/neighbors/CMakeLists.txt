target_sources(eddy_sim PRIVATE cell_list.cpp)
