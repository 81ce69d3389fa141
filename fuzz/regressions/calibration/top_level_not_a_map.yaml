%YAML:1.0<?xm="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d
-<--
