#!/usr/bin/python3
"""Hostile torch.save files for liblearn's state-dict reader (tests/learn/hostile_files_test.cpp).
  hostile_pickles.py DIR   writes DIR/<case>.pt for every case below, and DIR/ok.pt (a valid file
                           made the same way, so the cases differ from a readable file only where
                           they say)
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
        # a memo index of 2^27 (LONG_BINPUT): 2 GB of memo from a 40-byte pickle
        "memo_index": (b"\x80\x02}r" + struct.pack("<I", 2 ** 27) + b".", {}),
    }
    for name, (pkl, records) in cases.items():
        write(f"{out}/{name}.pt", pkl, records)
    print(" ".join(cases))


if __name__ == "__main__":
    main(sys.argv[1])
