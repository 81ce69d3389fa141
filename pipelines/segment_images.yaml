mspipe: 1
description: >-
  Instrument masks and anatomy labels for a folder of real endoscopic frames (any size), from the network trained
  on real cholecystectomy frames (docs/segmentation.md). Writes masks/<image stem>.png (255 = instrument, the
  input's size), labels/<stem>.png (mspipe label ids) and overlays/<stem>.jpg for the first frames.
args:
  images: {help: "folder of frames, or a glob such as 'frames/*.png'"}
  model: {default: "${MSPIPE_DATA}/models/endoscapes_unet.onnx", help: ONNX model}
  label_table: {default: "${MSPIPE_DATA}/models/endoscapes_unet_labels.txt", help: the model's label table}
  input_width: {default: 320, help: the model's input width (px)}
  input_height: {default: 192, help: the model's input height (px)}
  instrument_classes: {default: [instrument, saras_instrument], help: labels that make up the instrument mask}
  overlays: {default: 5, help: how many frames (the first) get an overlay}
nodes:
  images: {type: sensors.images, params: {images: "${images}"}}
  semantic:
    type: segmentation.semantic
    params: {model: "${model}", label_table: "${label_table}", input_width: "${input_width}",
             input_height: "${input_height}", overlay_file: ""}
  instruments: {type: segmentation.labels_to_mask, params: {classes: "${instrument_classes}"}}
  write: {type: segmentation.write_masks, params: {overlays: "${overlays}"}}
edges:
  - images.frames -> semantic.frames
  - semantic.frames -> instruments.frames
  - semantic.labels -> instruments.labels
  - instruments.frames -> write.frames
