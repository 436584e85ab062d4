# model: the DnD reference method (network, losses, trainer, predictor) on LibTorch alone.
# Depends only on dnd_util, dnd_pack, LibTorch and the standard library, so that DND_MODEL_ONLY=ON builds
# it on a machine that has nothing but a PyTorch wheel's LibTorch, CMake and ninja. It reads
# training packs (pack/pack_format.h), which `dnd pack` (ingest/pack/) writes.
dnd_folder_sources(sources)
dnd_library(dnd_model ${sources})
target_link_libraries(dnd_model PUBLIC dnd_util dnd_pack ${TORCH_LIBRARIES})
target_include_directories(dnd_model SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})

# `dnd train --distributed` (model/process_group.h): c10d's Gloo process group needs LibTorch's
# c10d headers, Gloo's headers (Debian: libgloo-dev; a PyTorch wheel ships them) and
# -DUSE_C10D_GLOO; without them --distributed is refused with a one-line error. NCCL only where
# the LibTorch has it (not Debian's): -DDND_WITH_NCCL=ON.
option(DND_WITH_NCCL "Build --backend nccl (needs a LibTorch built with NCCL)" OFF)
find_path(DND_C10D_GLOO_HEADER torch/csrc/distributed/c10d/ProcessGroupGloo.hpp
  HINTS ${TORCH_INCLUDE_DIRS})
find_path(DND_GLOO_INCLUDE_DIR gloo/config.h HINTS ${TORCH_INCLUDE_DIRS})
if(DND_C10D_GLOO_HEADER AND DND_GLOO_INCLUDE_DIR)
  set(dnd_c10d_definitions USE_C10D_GLOO DND_HAS_C10D_GLOO)
  if(DND_WITH_NCCL)
    list(APPEND dnd_c10d_definitions USE_C10D_NCCL DND_HAS_C10D_NCCL)
  endif()
  set_source_files_properties(process_group.cc PROPERTIES COMPILE_DEFINITIONS "${dnd_c10d_definitions}")
  if(NOT DND_GLOO_INCLUDE_DIR STREQUAL "/usr/include")
    target_include_directories(dnd_model SYSTEM PRIVATE ${DND_GLOO_INCLUDE_DIR})
  endif()
  message(STATUS "dnd train --distributed: c10d Gloo (${DND_GLOO_INCLUDE_DIR}/gloo)")
else()
  message(STATUS "dnd train --distributed: off (no c10d Gloo headers; Debian: libgloo-dev)")
endif()
dnd_folder_tests(dnd_model)
