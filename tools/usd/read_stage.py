"""What OpenUSD reads from a stage gasvdb wrote, as JSON (the USD export test's eyes).

    PYTHON_WITH_USD_CORE tools/usd/read_stage.py scene.usda

Opens the stage with pxr (usd-core), fails on any composition error, and prints its
metadata, every Volume with its fields (fieldName, fieldDataType, fieldClass and the
filePath time samples, resolved against the stage's folder), the meshes, the lights and the
cameras.
"""

import json
import os
import sys

from pxr import Sdf, Usd, UsdGeom, UsdLux, UsdShade, UsdVol


def main():
    path = sys.argv[1]
    stage = Usd.Stage.Open(path)
    if stage is None:
        sys.exit(f"pxr could not open {path}")
    root = os.path.dirname(os.path.abspath(path))
    out = {
        "up_axis": UsdGeom.GetStageUpAxis(stage),
        "meters_per_unit": UsdGeom.GetStageMetersPerUnit(stage),
        "start": stage.GetStartTimeCode() if stage.HasAuthoredTimeCodeRange() else None,
        "end": stage.GetEndTimeCode() if stage.HasAuthoredTimeCodeRange() else None,
        "fps": stage.GetFramesPerSecond(),
        "default_prim": str(stage.GetDefaultPrim().GetPath()),
        "volumes": [],
        "meshes": [],
        "lights": [],
        "cameras": [],
    }
    for prim in stage.Traverse():
        if prim.IsA(UsdVol.Volume):
            vol = UsdVol.Volume(prim)
            fields = {}
            for name, target in vol.GetFieldPaths().items():
                f = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(target))
                attr = f.GetFilePathAttr()
                times = attr.GetTimeSamples()
                samples = {}
                for t in times or [Usd.TimeCode.Default()]:
                    asset = attr.Get(t)
                    resolved = asset.resolvedPath or os.path.normpath(os.path.join(root, asset.path))
                    samples[str(int(t) if times else "default")] = {
                        "path": asset.path,
                        "exists": os.path.isfile(resolved),
                    }
                fields[name] = {
                    "field_name": f.GetFieldNameAttr().Get(),
                    "data_type": f.GetFieldDataTypeAttr().Get(),
                    "class": f.GetFieldClassAttr().Get(),
                    "samples": samples,
                }
            out["volumes"].append({"path": str(prim.GetPath()), "fields": fields})
        elif prim.IsA(UsdGeom.Mesh):
            m = UsdGeom.Mesh(prim)
            points = m.GetPointsAttr().Get()
            counts = m.GetFaceVertexCountsAttr().Get()
            binding = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()[0]
            color = None
            if binding:
                shader = binding.ComputeSurfaceSource()[0]
                if shader:
                    c = shader.GetInput("diffuseColor").Get()
                    color = [float(x) for x in c] if c is not None else None
            lo, hi = None, None
            if points:
                lo = [min(p[i] for p in points) for i in range(3)]
                hi = [max(p[i] for p in points) for i in range(3)]
            out["meshes"].append({
                "path": str(prim.GetPath()),
                "points": len(points or []),
                "faces": len(counts or []),
                "color": color,
                "min": lo,
                "max": hi,
            })
        elif prim.IsA(UsdLux.DistantLight) or prim.IsA(UsdLux.SphereLight):
            light = UsdLux.LightAPI(prim)
            xf = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())
            # Where −Z points, and where the origin went.
            d = xf.TransformDir((0, 0, -1))
            t = xf.ExtractTranslation()
            out["lights"].append({
                "path": str(prim.GetPath()),
                "type": prim.GetTypeName(),
                "intensity": light.GetIntensityAttr().Get(),
                "color": [float(x) for x in light.GetColorAttr().Get()],
                "direction": [d[0], d[1], d[2]],
                "position": [t[0], t[1], t[2]],
                "radius": UsdLux.SphereLight(prim).GetRadiusAttr().Get() if prim.IsA(UsdLux.SphereLight) else None,
            })
        elif prim.IsA(UsdGeom.Camera):
            cam = UsdGeom.Camera(prim).GetCamera(Usd.TimeCode.Default())
            xf = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())
            t = xf.ExtractTranslation()
            d = xf.TransformDir((0, 0, -1))
            out["cameras"].append({
                "path": str(prim.GetPath()),
                "vertical_fov": cam.GetFieldOfView(cam.FOVVertical),
                "aspect": cam.aspectRatio,
                "position": [t[0], t[1], t[2]],
                "forward": [d[0], d[1], d[2]],
            })
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
