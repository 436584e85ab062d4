# model: the DnD reference method (network, losses, trainer, predictor) on LibTorch alone.
# Depends only on dnd_util, dnd_pack, LibTorch and the standard library, so that DND_MODEL_ONLY=ON builds
# it on a machine that has nothing but a PyTorch wheel's LibTorch, CMake and ninja. It reads
# training packs (pack/pack_format.h), which `dnd pack` (ingest/pack/) writes.
dnd_folder_sources(sources)
dnd_library(dnd_model ${sources})
target_link_libraries(dnd_model PUBLIC dnd_util dnd_pack ${TORCH_LIBRARIES})
target_include_directories(dnd_model SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
dnd_folder_tests(dnd_model)
