# Sourced by tests/cli/*.sh. full_disk KIB CMD... runs CMD with every file it writes limited to
# KIB KiB (ulimit -f, with SIGXFSZ ignored so that a write beyond the limit fails with EFBIG the
# way a write to a full disk fails with ENOSPC): a disk that fills in the middle of a command's
# output, without root or a small file system. Returns CMD's exit code.
full_disk() {
    local kib=$1
    shift
    (
        trap '' XFSZ
        ulimit -f "$kib"
        exec "$@"
    )
}
# no_temporaries DIR: fails (with fail) when DIR holds a hidden file or folder (a temporary).
no_temporaries() {
    local left
    left=$(find "$1" -name '.*' ! -name . | head -3)
    [ -z "$left" ] || fail "temporaries left behind: $left"
}
