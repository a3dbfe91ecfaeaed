"""Face structure at run time: a face detector, 468 dense landmarks and the person's silhouette.

MediaPipe's BlazeFace short-range detector, face mesh and selfie segmentation (Apache-2.0,
shipped as ONNX files, run by ONNX Runtime on one thread, a few milliseconds each). The
alignment (:mod:`robocodraw.style.align`) and the part-aware drawing (:mod:`robocodraw.parts`)
are driven by them; evaluation uses other models (dlib's), never these.
"""

from robocodraw.face.detection import FaceDetection, detect_faces
from robocodraw.face.mesh import FaceMesh, face_mesh
from robocodraw.face.segmentation import person_mask
from robocodraw.face.structure import FaceCheck, find_face

__all__ = ["FaceCheck", "FaceDetection", "FaceMesh", "detect_faces", "face_mesh", "find_face", "person_mask"]
