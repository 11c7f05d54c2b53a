# Heat, smoke and combustion (thermo.h) and the stages that apply them (thermo_stages.h).
target_sources(eddy_sim PRIVATE thermo.cpp thermo_stages.cpp)
