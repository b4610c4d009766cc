add_library(quadsun_models INTERFACE)
