# Velocity-space meshes; built into the solver library (see solver/CMakeLists.txt).
