#!/usr/bin/python3
"""Trains the instrument and anatomy network of `segmentation.semantic` on real
laparoscopic frames (Endoscapes2023, split by patient) and exports it to ONNX
for OpenCV's dnn.

One command reproduces the shipped model from ../shared/data:

    /usr/bin/python3 tools/train_real_segmentation.py --data ../shared/data/surgical_images \\
        --out plugins/segmentation/models/endoscapes_unet.onnx \\
        --report docs/segmentation_training_report.json

`--quick` is the small configuration (fewer epochs, smaller network input) for
checks without CI; it runs in well under 15 minutes on 2 cores.

Data hygiene: the network trains on the official train videos only; the model
kept is the one with the best validation score (validation videos only); the
test videos are scored once, at the end, with that model, and never influence
anything. CholecSeg8k is not used: it comes from the same hospital and its
videos overlap Endoscapes' (see the data README).

The dataset's mask values are mapped to mspipe label names by the mapping files
in plugins/segmentation/models/datasets/ (the same files the C++ side reads);
the output label table lists the network's channels in order with mspipe's
names and colours (core/include/mspipe/payloads/surgical_labels.hpp), as the
stage expects. Debian's python3-torch, python3-onnx, python3-numpy, python3-pil.
Everything random comes from --seed and torch runs deterministically: the same
data, seed and thread count write the same weights.
"""

import argparse
import hashlib
import json
import os
import re
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from train_segmentation import read_list  # noqa: E402  (a sensors.record folder's file list)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LABELS_HEADER = os.path.join(ROOT, "core", "include", "mspipe", "payloads", "surgical_labels.hpp")
MAPPINGS = os.path.join(ROOT, "plugins", "segmentation", "models", "datasets")
IGNORE = 255  # label value no loss or score counts


def mspipe_labels():
    """mspipe's label set (id, name, BGR) read from the C++ header, the one source."""
    pattern = re.compile(r'\{(\d+), "([a-z_0-9]+)", cv::Vec3b\((\d+), (\d+), (\d+)\)\}')
    with open(LABELS_HEADER) as f:
        found = [(int(m[1]), m[2], (int(m[3]), int(m[4]), int(m[5]))) for m in pattern.finditer(f.read())]
    if not found:
        sys.exit(f"{LABELS_HEADER}: no labels found")
    return found


def read_mapping(path, known):
    """A dataset mapping file: `value name` per line, name a mspipe label or `ignore`."""
    mapping = {}
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 2 or not parts[0].isdigit() or int(parts[0]) > 255:
                sys.exit(f"{path}:{n}: expected 'value name' with a value 0-255, got {line!r}")
            if parts[1] != "ignore" and parts[1] not in known:
                sys.exit(f"{path}:{n}: '{parts[1]}' is not a mspipe label")
            mapping[int(parts[0])] = parts[1]
    return mapping


def lookup_table(mapping, channels, path):
    """A 256-entry table from mask value to network channel (IGNORE for ignore and unmapped)."""
    lut = np.full(256, IGNORE, np.uint8)
    for value, name in mapping.items():
        if name == "ignore":
            continue
        if name not in channels:
            sys.exit(f"{path}: label '{name}' is not one of the network's channels {channels}")
        lut[value] = channels.index(name)
    return lut, set(mapping)


def load_endoscapes(folder, mapping_path, channels, known, size):
    """Frames of the official split: {'train'|'val'|'test': (images, labels, videos, names)}."""
    mapping = read_mapping(mapping_path, known)
    lut, allowed = lookup_table(mapping, channels, mapping_path)
    with open(os.path.join(folder, "matches.json")) as f:
        matches = json.load(f)
    split = {}
    for key in sorted(matches, key=lambda k: (int(k.split("_")[0]), int(k.split("_")[1]))):
        entry = matches[key]
        part, video = entry["folders"][1], int(entry["annotations"][0]["video_id"])
        img_path = os.path.join(folder, "images", key + ".jpg")
        mask_path = os.path.join(folder, "masks", key + ".png")
        img = Image.open(img_path).convert("RGB")
        mask = Image.open(mask_path)
        if mask.size != img.size:
            sys.exit(f"{mask_path}: {mask.size} pixels but the image has {img.size}")
        raw = np.asarray(mask)
        bad = set(np.unique(raw).tolist()) - allowed
        if bad:
            sys.exit(f"{mask_path}: mask values {sorted(bad)} are not in {mapping_path}")
        # BGR, as cv::dnn gets it from OpenCV's imread.
        img = np.asarray(img.resize(size, Image.BILINEAR))[:, :, ::-1]
        lbl = lut[np.asarray(Image.fromarray(raw).resize(size, Image.NEAREST))]
        bucket = split.setdefault(part, ([], [], [], []))
        bucket[0].append(np.ascontiguousarray(img.transpose(2, 0, 1)))
        bucket[1].append(lbl.astype(np.int64))
        bucket[2].append(video)
        bucket[3].append(key)
    out = {}
    for part, (imgs, lbls, vids, names) in split.items():
        out[part] = (torch.from_numpy(np.stack(imgs)), torch.from_numpy(np.stack(lbls)), vids, names)
    return out


def load_recordings(folders, channels, labels, size):
    """Frames of the synthetic scene (sensors.record folders with labels): its instruments become the
    instrument channel, everything else background (its anatomy is a prostatectomy's, not in the channels)."""
    lut = np.zeros(256, np.uint8)
    for i, name, _ in labels:
        if name in ("instrument", "saras_instrument"):
            lut[i] = channels.index("instrument")
    images, targets = [], []
    for folder in folders:
        rgb, lab = read_list(folder, "rgb"), read_list(folder, "labels")
        if len(rgb) != len(lab):
            sys.exit(f"{folder}: {len(rgb)} images but {len(lab)} label images")
        for a, b in zip(rgb, lab):
            # The recorder writes BGR pixels as PNG (OpenCV): PIL reads RGB, so reverse to BGR.
            img = np.asarray(Image.open(a).convert("RGB").resize(size, Image.BILINEAR))[:, :, ::-1]
            lbl = lut[np.asarray(Image.open(b).resize(size, Image.NEAREST)).astype(np.uint8)]
            images.append(np.ascontiguousarray(img.transpose(2, 0, 1)))
            targets.append(lbl.astype(np.int64))
    if not images:
        sys.exit("no frames in " + ", ".join(folders))
    return torch.from_numpy(np.stack(images)), torch.from_numpy(np.stack(targets))


# ----------------------------------------------------------------------------------------------------------------
# The network: a U-Net with a stride-2 stem, four levels, only operations OpenCV 4.6's ONNX importer runs
# (Conv, BatchNormalization, Relu, MaxPool, ConvTranspose, Concat). Scores at half the input size; the stage
# upsamples them to the frame.


def conv_bn(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


def block(cin, cout):
    return nn.Sequential(conv_bn(cin, cout), conv_bn(cout, cout))


class StemUNet(nn.Module):
    def __init__(self, num_classes, widths=(16, 32, 64, 96)):
        super().__init__()
        w0, w1, w2, w3 = widths
        self.stem = nn.Sequential(conv_bn(3, w0, 2), conv_bn(w0, w0))
        self.enc1, self.enc2, self.enc3 = block(w0, w1), block(w1, w2), block(w2, w3)
        self.up3, self.dec3 = nn.ConvTranspose2d(w3, w2, 2, stride=2), block(2 * w2, w2)
        self.up2, self.dec2 = nn.ConvTranspose2d(w2, w1, 2, stride=2), block(2 * w1, w1)
        self.up1, self.dec1 = nn.ConvTranspose2d(w1, w0, 2, stride=2), block(2 * w0, w0)
        self.head = nn.Conv2d(w0, num_classes, 1)

    def forward(self, x):
        s = self.stem(x)
        e1 = self.enc1(F.max_pool2d(s, 2))
        e2 = self.enc2(F.max_pool2d(e1, 2))
        b = self.enc3(F.max_pool2d(e2, 2))
        d3 = self.dec3(torch.cat([self.up3(b), e2], 1))
        d2 = self.dec2(torch.cat([self.up2(d3), e1], 1))
        d1 = self.dec1(torch.cat([self.up1(d2), s], 1))
        return self.head(d1)


# ----------------------------------------------------------------------------------------------------------------
# Augmentation, batched on tensors. Geometry: random zoom, aspect, rotation, shift and flip, one affine warp
# per image (bilinear for the image, nearest for the labels). Photometry: brightness, contrast, saturation,
# channel gains, gamma, blur, sensor noise, and synthetic specular highlights (white blobs, labels unchanged).


def rand(gen, *shape, lo=0.0, hi=1.0):
    return lo + (hi - lo) * torch.rand(*shape, generator=gen)


def augment(x, y, out_hw, gen):
    n = x.shape[0]
    zoom = torch.exp(rand(gen, n, lo=np.log(0.75), hi=np.log(1.6)))
    aspect = torch.exp(rand(gen, n, lo=-0.2, hi=0.2))
    angle = rand(gen, n, lo=-0.45, hi=0.45)
    flip = torch.where(rand(gen, n) < 0.5, -1.0, 1.0)
    vflip = torch.where(rand(gen, n) < 0.2, -1.0, 1.0)
    sx, sy = flip * aspect.sqrt() / zoom, vflip / aspect.sqrt() / zoom
    cos, sin = torch.cos(angle), torch.sin(angle)
    theta = torch.zeros(n, 2, 3)
    theta[:, 0, 0], theta[:, 0, 1] = sx * cos, -sy * sin
    theta[:, 1, 0], theta[:, 1, 1] = sx * sin, sy * cos
    theta[:, 0, 2], theta[:, 1, 2] = rand(gen, n, lo=-0.25, hi=0.25), rand(gen, n, lo=-0.25, hi=0.25)
    grid = F.affine_grid(theta, (n, 3, out_hw[0], out_hw[1]), align_corners=False)
    # Pixels warped in from outside the frame are black and background, as an endoscope's dark surround.
    xi = F.grid_sample(x.float() / 255.0, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    yi = F.grid_sample(y.unsqueeze(1).float(), grid, mode="nearest", padding_mode="zeros", align_corners=False)
    yi = yi.squeeze(1).long()

    # Photometric changes.
    gain = torch.exp(rand(gen, n, 1, 1, 1, lo=-0.5, hi=0.4))
    channel = torch.exp(rand(gen, n, 3, 1, 1, lo=-0.15, hi=0.15))
    xi = xi * gain * channel
    mean = xi.mean(dim=(1, 2, 3), keepdim=True)
    xi = (xi - mean) * rand(gen, n, 1, 1, 1, lo=0.7, hi=1.3) + mean
    grey = xi.mean(dim=1, keepdim=True)
    xi = (xi - grey) * rand(gen, n, 1, 1, 1, lo=0.5, hi=1.4) + grey
    xi = xi.clamp(0, 1) ** torch.exp(rand(gen, n, 1, 1, 1, lo=-0.3, hi=0.3))
    # Blur (defocus, motion) on about a third of the images.
    blur = rand(gen, n) < 0.35
    if blur.any():
        k = 5
        sigma = rand(gen, int(blur.sum()), lo=0.5, hi=1.6)
        r = torch.arange(k) - k // 2
        g = torch.exp(-(r[None, :] ** 2) / (2 * sigma[:, None] ** 2))
        g = g / g.sum(1, keepdim=True)
        sel = xi[blur]
        m = sel.shape[0]
        kx = g[:, None, None, :].repeat_interleave(3, 0)
        ky = g[:, None, :, None].repeat_interleave(3, 0)
        sel = F.conv2d(F.pad(sel.reshape(1, 3 * m, *sel.shape[2:]), (k // 2, k // 2, 0, 0), mode="reflect"), kx,
                       groups=3 * m)
        sel = F.conv2d(F.pad(sel, (0, 0, k // 2, k // 2), mode="reflect"), ky, groups=3 * m)
        xi[blur] = sel.reshape(m, 3, *xi.shape[2:])
    # Specular highlights: a few small saturated blobs per image on half the images.
    spec = rand(gen, n) < 0.5
    h, w = out_hw
    yy, xx = torch.meshgrid(torch.arange(h).float(), torch.arange(w).float(), indexing="ij")
    for i in torch.nonzero(spec).flatten().tolist():
        for _ in range(int(rand(gen, 1, lo=1, hi=6))):
            cx, cy = float(rand(gen, 1, hi=w)), float(rand(gen, 1, hi=h))
            rx, ry = float(rand(gen, 1, lo=1.5, hi=8)), float(rand(gen, 1, lo=1.0, hi=5))
            blob = torch.exp(-(((xx - cx) / rx) ** 2 + ((yy - cy) / ry) ** 2))
            xi[i] = xi[i] + blob * float(rand(gen, 1, lo=0.5, hi=1.2))
    # Sensor noise.
    xi = xi + torch.randn(xi.shape, generator=gen) * rand(gen, n, 1, 1, 1, lo=0.0, hi=0.04)
    return xi.clamp(0, 1), yi


def centre_input(x, out_hw):
    """The whole frame resized to the network input, as the stage does (cv::resize, bilinear)."""
    return F.interpolate(x.float() / 255.0, size=out_hw, mode="bilinear", align_corners=False)


# ----------------------------------------------------------------------------------------------------------------
# Scores.


def confusion(pred, target, n):
    keep = target != IGNORE
    idx = target[keep] * n + pred[keep]
    return torch.bincount(idx, minlength=n * n).reshape(n, n)


def iou_of(conf):
    tp = conf.diag().double()
    union = conf.sum(0).double() + conf.sum(1).double() - tp
    return [float(tp[i] / union[i]) if union[i] > 0 else float("nan") for i in range(conf.shape[0])]


def binary(conf, c):
    tp = float(conf[c, c])
    fp = float(conf[:, c].sum()) - tp
    fn = float(conf[c, :].sum()) - tp
    return {"iou": tp / max(tp + fp + fn, 1), "precision": tp / max(tp + fp, 1), "recall": tp / max(tp + fn, 1)}


def predict(model, x, in_hw, full_hw, batch=8):
    """Labels at the label image's size: scores upsampled bilinearly, as the stage does."""
    model.eval()
    out = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            s = model(centre_input(x[i:i + batch], in_hw))
            out.append(F.interpolate(s, size=full_hw, mode="bilinear", align_corners=False).argmax(1))
    return torch.cat(out)


def score(model, data, n, in_hw, instrument):
    x, y, vids, _ = data
    pred = predict(model, x, in_hw, tuple(y.shape[1:]))
    pooled = confusion(pred, y, n)
    per_video = {}
    for v in sorted(set(vids)):
        sel = [i for i, u in enumerate(vids) if u == v]
        per_video[str(v)] = binary(confusion(pred[sel], y[sel], n), instrument)
    return pooled, per_video


def inline_identities(path):
    """Constant folding shares equal initializers through Identity nodes, which OpenCV 4.6's ONNX importer
    cannot read ("Identity ... inputs.size()"): give each consumer its own copy instead."""
    import onnx
    from onnx import numpy_helper
    model = onnx.load(path)
    inits = {i.name: i for i in model.graph.initializer}
    for node in [n for n in model.graph.node if n.op_type == "Identity" and n.input[0] in inits]:
        copy = numpy_helper.from_array(numpy_helper.to_array(inits[node.input[0]]), node.output[0])
        model.graph.initializer.append(copy)
        model.graph.node.remove(node)
    onnx.save(model, path)


def export(model, in_hw, path):
    model.eval()
    torch.onnx.export(model, torch.zeros(1, 3, *in_hw), path, opset_version=11, input_names=["image"],
                      output_names=["logits"], do_constant_folding=True)
    inline_identities(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "surgical_images"),
                    help="the surgical_images folder of ../shared/data")
    ap.add_argument("--out", required=True, help="ONNX file to write (its label table is written beside it)")
    ap.add_argument("--report", help="JSON training report")
    ap.add_argument("--quick", action="store_true", help="small configuration (< 15 min on 2 cores)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--epochs", type=int)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--lr", type=float, default=4e-3)
    ap.add_argument("--input", type=int, nargs=2, metavar=("W", "H"), help="network input size")
    ap.add_argument("--widths", type=int, nargs=4, default=[16, 32, 64, 96])
    ap.add_argument("--eval-every", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--synthetic", nargs="+", default=[],
                    help="also train on these synthetic recordings (sensors.record folders with labels)")
    ap.add_argument("--no-real", action="store_true",
                    help="train on the synthetic recordings alone (validation and test stay real)")
    args = ap.parse_args()
    epochs = args.epochs or (12 if args.quick else 100)
    in_w, in_h = args.input or ((224, 128) if args.quick else (320, 192))
    in_hw = (in_h, in_w)
    # Stored at a size a little above the network input, so zoomed-in crops keep detail.
    store = (int(in_w * 1.5) // 2 * 2, int(in_h * 1.5) // 2 * 2)

    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)

    labels = mspipe_labels()
    known = {name: (i, bgr) for i, name, bgr in labels}
    mapping_path = os.path.join(MAPPINGS, "endoscapes2023.txt")
    channels = ["background", "instrument", "cystic_plate", "calot_triangle", "cystic_artery", "cystic_duct",
                "gallbladder"]
    instrument = channels.index("instrument")
    n = len(channels)
    t_load = time.time()
    data = load_endoscapes(os.path.join(args.data, "endoscapes_seg50"), mapping_path, channels, known, store)
    for part in ("train", "val", "test"):
        if part not in data:
            sys.exit(f"{args.data}: no {part} frames in endoscapes_seg50/matches.json")
    x, y, train_videos, _ = data["train"]
    synthetic_frames = 0
    if args.synthetic:
        xs, ys = load_recordings(args.synthetic, channels, labels, store)
        synthetic_frames = len(xs)
        x, y = (xs, ys) if args.no_real else (torch.cat([x, xs]), torch.cat([y, ys]))
        if args.no_real:
            train_videos = []
    elif args.no_real:
        sys.exit("--no-real needs --synthetic")
    print(f"train {len(x)} frames ({len(set(train_videos))} real videos, {synthetic_frames} synthetic), "
          f"val {len(data['val'][0])}, test {len(data['test'][0])}; stored {store[0]}x{store[1]}, input {in_w}x{in_h}, {n} classes "
          f"(loaded in {time.time() - t_load:.0f} s)", flush=True)

    counts = torch.bincount(y[y != IGNORE].flatten(), minlength=n).double()
    weights = (counts.sum() / counts.clamp(min=1)).sqrt()
    weights = (weights / weights.mean()).float()

    model = StemUNet(n, tuple(args.widths))
    params = sum(p.numel() for p in model.parameters())
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    steps_per_epoch = (len(x) + args.batch - 1) // args.batch
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=epochs * steps_per_epoch,
                                                pct_start=0.15)
    gen = torch.Generator().manual_seed(args.seed)
    best, best_state, best_epoch, history = -1.0, None, 0, []
    t0 = time.time()
    for epoch in range(epochs):
        model.train()
        order = torch.randperm(len(x), generator=gen)
        total = 0.0
        for i in range(0, len(x), args.batch):
            idx = order[i:i + args.batch]
            xb, yb = augment(x[idx], y[idx], in_hw, gen)
            logits = F.interpolate(model(xb), size=in_hw, mode="bilinear", align_corners=False)
            ce = F.cross_entropy(logits, yb, weight=weights, ignore_index=IGNORE)
            # Soft Dice on the instrument channel: the score the semantic filter depends on.
            valid = (yb != IGNORE).float()
            p = logits.softmax(1)[:, instrument] * valid
            t = (yb == instrument).float()
            dice = 1 - (2 * (p * t).sum() + 1) / (p.sum() + t.sum() + 1)
            loss = ce + 0.5 * dice
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            total += float(loss) * len(idx)
        line = f"epoch {epoch + 1}/{epochs}: loss {total / len(x):.4f} ({time.time() - t0:.0f} s)"
        if (epoch + 1) % args.eval_every == 0 or epoch == epochs - 1:
            pooled, _ = score(model, data["val"], n, in_hw, instrument)
            iou = iou_of(pooled)
            inst = binary(pooled, instrument)["iou"]
            miou = float(np.nanmean(iou))
            # Model selection on the validation videos: instrument IoU first (what the SLAM's semantic
            # filter uses), mean IoU as the tie-breaker.
            key = inst + 0.25 * miou
            history.append({"epoch": epoch + 1, "val_instrument_iou": inst, "val_miou": miou})
            line += f", val instrument IoU {inst:.3f}, mIoU {miou:.3f}"
            if key > best:
                best, best_epoch = key, epoch + 1
                best_state = {k: v.clone() for k, v in model.state_dict().items()}
                line += " (kept)"
        print(line, flush=True)
    train_s = time.time() - t0
    model.load_state_dict(best_state)

    report = {"data": "Endoscapes2023 segmentation subset (endoscapes_seg50), official split by patient",
              "mapping": os.path.relpath(mapping_path, ROOT), "seed": args.seed, "epochs": epochs,
              "selected_epoch": best_epoch, "quick": args.quick, "input": [in_w, in_h], "widths": args.widths,
              "parameters": params, "threads": args.threads, "train_seconds": round(train_s, 1),
              "train_frames": len(x), "train_videos": sorted(set(train_videos)),
              "synthetic_frames": synthetic_frames, "synthetic_recordings": args.synthetic,
              "val_videos": sorted(set(data["val"][2])), "test_videos": sorted(set(data["test"][2])),
              "classes": channels, "history": history}
    for part in ("val", "test"):
        pooled, per_video = score(model, data[part], n, in_hw, instrument)
        iou = iou_of(pooled)
        report[part] = {"frames": len(data[part][0]), "instrument": binary(pooled, instrument),
                        "iou": {channels[i]: iou[i] for i in range(n)},
                        "miou": float(np.nanmean(iou)), "instrument_per_video": per_video}
        print(f"{part}: instrument IoU {report[part]['instrument']['iou']:.3f} "
              f"(precision {report[part]['instrument']['precision']:.3f}, "
              f"recall {report[part]['instrument']['recall']:.3f}), mIoU {report[part]['miou']:.3f}", flush=True)

    export(model, in_hw, args.out)
    table = os.path.splitext(args.out)[0] + "_labels.txt"
    with open(table, "w") as f:
        f.write("# Label table of " + os.path.basename(args.out) + ": one line per output channel, in order:\n"
                "# channel name red green blue. Names are mspipe labels (core/include/mspipe/payloads/"
                "surgical_labels.hpp);\n# written by tools/train_real_segmentation.py.\n")
        for c, name in enumerate(channels):
            b, g, r = known[name][1]
            f.write(f"{c} {name} {r} {g} {b}\n")
    with open(args.out, "rb") as f:
        report["onnx_sha256"] = hashlib.sha256(f.read()).hexdigest()
    report["onnx"] = os.path.relpath(args.out, ROOT)
    report["label_table"] = os.path.relpath(table, ROOT)
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.2f} MB, {params} parameters), {table}")
    if args.report:
        with open(args.report, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
