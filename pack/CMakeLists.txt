# pack: the training-pack format (pack/pack_format.h), its reader and its array writer, on util
# alone: util <- pack <- {ingest (dnd pack), model (trainer, predictor)}.
dnd_folder_sources(sources)
dnd_library(dnd_pack ${sources})
target_link_libraries(dnd_pack PUBLIC dnd_util)
dnd_folder_tests(dnd_pack)
