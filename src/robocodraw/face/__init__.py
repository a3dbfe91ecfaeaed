"""Face structure at run time: a face detector, 468 dense landmarks and the person's silhouette.

MediaPipe's BlazeFace short-range detector, face mesh and selfie segmentation (Apache-2.0,
shipped as ONNX files, run by ONNX Runtime on one thread, a few milliseconds each), and the
alignment they drive (:func:`align_face`: the photo turned, scaled and cropped to the frame every
later stage works in, :mod:`robocodraw.face.align`). The style transfer and the part-aware drawing
(:mod:`robocodraw.parts`) start from the aligned face; evaluation uses other models (dlib's), never these.
"""

from robocodraw.face.align import AlignConfig, AlignedFace, align_face, facial_crop, prepare_unaligned
from robocodraw.face.detection import FaceDetection, detect_faces
from robocodraw.face.mesh import FaceMesh, face_mesh
from robocodraw.face.segmentation import person_mask
from robocodraw.face.structure import FaceCheck, find_face

__all__ = ["AlignConfig", "AlignedFace", "FaceCheck", "FaceDetection", "FaceMesh", "align_face", "detect_faces", "face_mesh",
           "facial_crop", "find_face", "person_mask", "prepare_unaligned"]
