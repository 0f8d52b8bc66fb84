#!/usr/bin/python3
"""Hostile torch.save files for liblearn's state-dict reader (tests/learn/hostile_files_test.cpp).
  hostile_pickles.py DIR   writes DIR/<case>.pt for every case below, and DIR/ok.pt (a valid file
                           made the same way, so the cases differ from a readable file only where
                           they say)
  hostile_pickles.py flip FILE SUFFIX          flips a bit of the record ending in SUFFIX
  hostile_pickles.py replace FILE SUFFIX A B   replaces A by B in that record
  (both rewrite the zip with fresh CRC-32s: the damage is one a CRC cannot see)
Each is a zip as torch.save writes it (ARCHIVE/data.pkl, ARCHIVE/data/<key>, ARCHIVE/version),
made byte by byte with zipfile, so nothing here depends on torch being able to write them."""
import struct
import sys
import zipfile


def long1(v):
    b = v.to_bytes(8, "little", signed=True)
    return b"\x8a\x08" + b


def text(s):
    b = s.encode()
    return b"X" + struct.pack("<I", len(b)) + b


def tensor(key, numel, offset, sizes, strides):
    """_rebuild_tensor_v2(storage, offset, sizes, strides, False, OrderedDict())."""
    pid = b"(" + text("storage") + b"ctorch\nFloatStorage\n" + text(key) + text("cpu") + long1(numel) + b"t"
    ints = lambda xs: b"(" + b"".join(long1(x) for x in xs) + b"t"
    args = b"(" + pid + b"Q" + long1(offset) + ints(sizes) + ints(strides) + b"\x89" + \
        b"ccollections\nOrderedDict\n)R" + b"t"
    return b"ctorch._utils\n_rebuild_tensor_v2\n" + args + b"R"


def items(entries):
    """name-value pairs of a dict pickle, each followed by SETITEM."""
    return b"".join(text(k) + v + b"s" for k, v in entries)


def write(path, pkl, records):
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        z.writestr("archive/data.pkl", pkl)
        for key, data in records.items():
            z.writestr(f"archive/data/{key}", data)
        z.writestr("archive/version", b"3\n")


def file_cases(out, ok_pkl, ok_records):
    """Cases at the file level rather than in the pickle."""
    # a zip bomb's shape: the same records, deflated (torch.save stores every record)
    with zipfile.ZipFile(f"{out}/deflated.pt", "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("archive/data.pkl", ok_pkl)
        for key, data in ok_records.items():
            z.writestr(f"archive/data/{key}", b"\0" * (1 << 20) if key == "0" else data)
        z.writestr("archive/version", b"3\n")
    # one bit flipped in the tensor data, the zip's CRC-32 left as it was
    raw = bytearray(open(f"{out}/ok.pt", "rb").read())
    at = raw.find(ok_records["0"])
    raw[at + 5] ^= 0x10
    open(f"{out}/bit_flip.pt", "wb").write(raw)
    # an empty file, and a text file saved under a .pt name
    open(f"{out}/empty.pt", "wb").close()
    open(f"{out}/text.pt", "w").write("<html><body>404 Not Found</body></html>\n")
    # the end of a valid file cut off
    open(f"{out}/truncated.pt", "wb").write(bytes(raw[: len(raw) // 2]))
    # a whole pickled module: NEWOBJ of a Python class, as torch.save(model) writes
    write(f"{out}/pickled_module.pt", b"\x80\x02ctorch.nn.modules.linear\nLinear\n)\x81}b.", {})
    # the archive's layout, which PyTorchStreamReader checks in its constructor (where libtorch
    # 1.13 leaks when it throws; found by fuzzing): no version record, a version it does not
    # read, records in two folders, a record outside any folder
    def zipped(name, files):
        with zipfile.ZipFile(f"{out}/{name}.pt", "w", zipfile.ZIP_STORED) as z:
            for path, data in files:
                z.writestr(path, data)
    zipped("no_version", [("archive/data.pkl", ok_pkl)])
    zipped("version_99", [("archive/data.pkl", ok_pkl), ("archive/version", b"99\n")])
    zipped("version_text", [("archive/data.pkl", ok_pkl), ("archive/version", b"three\n")])
    zipped("two_folders", [("archive/data.pkl", ok_pkl), ("other/version", b"3\n")])
    zipped("no_folder", [("data.pkl", ok_pkl), ("version", b"3\n")])
    return ["deflated", "bit_flip", "empty", "text", "truncated", "pickled_module", "no_version", "version_99",
            "version_text", "two_folders", "no_folder"]


def main(out):
    floats = lambda n: struct.pack(f"<{n}f", *range(n))
    cases = {
        # readable: one float tensor of 4 elements
        "ok": (b"\x80\x02}" + items([("w", tensor("0", 4, 0, [4], [1]))]) + b".", {"0": floats(4)}),
        # a list that contains itself, in the metadata
        "self_list": (b"\x80\x02}" + text("m") + b"]q\x00h\x00as.", {}),
        # 100 000 nested lists: recursion in a reader (and in a destructor) that walks them
        "deep_lists": (b"\x80\x02}" + text("m") + b"]" * 100000 + b"a" * 99999 + b"s.", {}),
        # a storage record shorter than one element
        "short_record": (b"\x80\x02}" + items([("w", tensor("0", 1, 0, [1], [1]))]) + b".", {"0": b"\x00\x00"}),
        # a record that is not a whole number of elements
        "partial_record": (b"\x80\x02}" + items([("w", tensor("0", 2, 0, [2], [1]))]) + b".", {"0": b"\x00" * 6}),
        # an offset near 2^62: offset x element size wraps negative
        "offset_wrap": (b"\x80\x02}" + items([("w", tensor("0", 4, 2 ** 62 - 16, [16], [1]))]) + b".",
                        {"0": floats(4)}),
        # an offset past the storage
        "offset_past": (b"\x80\x02}" + items([("w", tensor("0", 4, 3, [4], [1]))]) + b".", {"0": floats(4)}),
        # a stride-0 view of 2^28 elements over one float
        "stride_zero": (b"\x80\x02}" + items([("w", tensor("0", 1, 0, [2 ** 28], [0]))]) + b".", {"0": floats(1)}),
        # sizes whose product overflows 64 bits
        "size_overflow": (b"\x80\x02}" + items([("w", tensor("0", 4, 0, [2 ** 40, 2 ** 40], [1, 1]))]) + b".",
                          {"0": floats(4)}),
        # negative stride
        "negative_stride": (b"\x80\x02}" + items([("w", tensor("0", 4, 3, [4], [-1]))]) + b".", {"0": floats(4)}),
        # a pickle bomb: 4 MB of NONE opcodes, one value each (took 1.1 GB)
        "pickle_bomb": (b"\x80\x02}" + b"N" * ((4 << 20) - 64) + b".", {}),
        # a memo index of 2^27 (LONG_BINPUT): 2 GB of memo from a 40-byte pickle
        "memo_index": (b"\x80\x02}r" + struct.pack("<I", 2 ** 27) + b".", {}),
    }
    for name, (pkl, records) in cases.items():
        write(f"{out}/{name}.pt", pkl, records)
    names = list(cases) + file_cases(out, *cases["ok"])
    # wrappers users have: {'state_dict': ...} from a training script, "module." names from DDP
    write(f"{out}/wrapped.pt", b"\x80\x02}" + text("state_dict") + b"}" + items([("w", tensor("0", 4, 0, [4], [1]))]) +
          b"s" + text("epoch") + b"K\x07s.", {"0": floats(4)})
    write(f"{out}/ddp.pt", b"\x80\x02}" + items([("module.w", tensor("0", 4, 0, [4], [1]))]) + b".", {"0": floats(4)})
    print(" ".join(names))


def rewrite(path, suffix, change):
    """Rewrites the zip at `path` with change(bytes) applied to the record ending in `suffix`;
    zipfile computes every CRC-32 afresh, so the file is a consistent zip with other content."""
    with zipfile.ZipFile(path) as z:
        entries = [(i, z.read(i.filename)) for i in z.infolist()]
    hit = [i.filename for i, _ in entries if i.filename.endswith(suffix)]
    assert len(hit) == 1, (suffix, hit)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        for info, data in entries:
            z.writestr(info.filename, change(data) if info.filename == hit[0] else data)


if __name__ == "__main__":
    # hostile_pickles.py DIR | flip FILE RECORD_SUFFIX | replace FILE RECORD_SUFFIX OLD NEW
    if sys.argv[1] == "flip":
        rewrite(sys.argv[2], sys.argv[3], lambda b: bytes([b[0] ^ 0x40]) + b[1:])
    elif sys.argv[1] == "replace":
        old, new = sys.argv[4].encode(), sys.argv[5].encode()

        def swap(b):
            assert old in b, old
            return b.replace(old, new, 1)
        rewrite(sys.argv[2], sys.argv[3], swap)
    else:
        main(sys.argv[1])
