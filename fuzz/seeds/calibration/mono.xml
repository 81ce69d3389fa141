<?xml version="1.0"?>
<opencv_storage>
<image_width>320</image_width><image_height>240</image_height>
<camera_matrix type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt>
  <data>300. 0. 160. 0. 300. 120. 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix"><rows>1</rows><cols>4</cols><dt>d</dt>
  <data>0.1 -0.2 0. 0.</data></distortion_coefficients>
<distortion_model>equidistant</distortion_model>
</opencv_storage>
