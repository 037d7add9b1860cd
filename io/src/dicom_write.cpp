// DICOM output: one slice from an explicit header description (dicom_slice.hpp) and a whole
// volume as a CT series (writeDicomSeries).
#include "internal.hpp"
#include "vcnav/engine/patient_position.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/dicom_slice.hpp"
#include "vcnav/io/errors.hpp"

#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmFileMetaInformation.h>
#include <gdcmTag.h>
#include <gdcmTransferSyntax.h>
#include <gdcmUIDGenerator.h>
#include <gdcmVR.h>
#include <gdcmWriter.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace vcnav::io {
namespace fs = std::filesystem;

namespace {

void putString(gdcm::DataSet& ds, std::uint16_t g, std::uint16_t e, gdcm::VR vr, std::string v) {
    // DICOM values have even length: UIDs pad with NUL, text with a space.
    if (v.size() % 2) v += (vr == gdcm::VR::UI) ? '\0' : ' ';
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(vr);
    de.SetByteValue(v.data(), static_cast<std::uint32_t>(v.size()));
    ds.Replace(de);
}
void putUS(gdcm::DataSet& ds, std::uint16_t g, std::uint16_t e, int value) {
    const auto v = static_cast<std::uint16_t>(value);
    const char b[2] = {static_cast<char>(v & 0xff), static_cast<char>(v >> 8)};
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(gdcm::VR::US);
    de.SetByteValue(b, 2);
    ds.Replace(de);
}
// DS values hold at most 16 characters: the most precise %g form that fits.
std::string ds(double v) {
    char buf[64];
    for (int p = 15; p >= 1; --p) {
        std::snprintf(buf, sizeof buf, "%.*g", p, v);
        if (std::strlen(buf) <= 16) return buf;
    }
    return "0";
}
template <std::size_t N> std::string dsList(const std::array<double, N>& a) {
    std::string s;
    for (std::size_t i = 0; i < N; ++i) s += (i ? "\\" : "") + ds(a[i]);
    return s;
}

} // namespace

std::string newDicomUid() {
    gdcm::UIDGenerator gen;
    const char* uid = gen.Generate();
    return uid ? uid : "";
}

void writeDicomSlice(const fs::path& file, const DicomSliceSpec& s) {
    gdcm::Writer writer;
    gdcm::File& f = writer.GetFile();
    gdcm::DataSet& d = f.GetDataSet();
    const std::string sop = s.sopInstanceUid.empty() ? newDicomUid() : s.sopInstanceUid;
    putString(d, 0x0008, 0x0008, gdcm::VR::CS, "ORIGINAL\\PRIMARY\\AXIAL");
    putString(d, 0x0008, 0x0016, gdcm::VR::UI, s.sopClassUid);
    putString(d, 0x0008, 0x0018, gdcm::VR::UI, sop);
    putString(d, 0x0008, 0x0060, gdcm::VR::CS, s.modality);
    putString(d, 0x0008, 0x0070, gdcm::VR::LO, "vcnav");
    putString(d, 0x0008, 0x103E, gdcm::VR::LO, s.seriesDescription);
    putString(d, 0x0010, 0x0010, gdcm::VR::PN, "VCNAV^PHANTOM");
    putString(d, 0x0010, 0x0020, gdcm::VR::LO, "VCNAV0001");
    if (s.sliceThickness) putString(d, 0x0018, 0x0050, gdcm::VR::DS, ds(*s.sliceThickness));
    if (s.patientPosition) putString(d, 0x0018, 0x5100, gdcm::VR::CS, *s.patientPosition);
    putString(d, 0x0020, 0x000D, gdcm::VR::UI, s.studyUid);
    if (s.seriesUid) putString(d, 0x0020, 0x000E, gdcm::VR::UI, *s.seriesUid);
    putString(d, 0x0020, 0x0011, gdcm::VR::IS, std::to_string(s.seriesNumber));
    putString(d, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(s.instanceNumber));
    if (s.imagePosition) putString(d, 0x0020, 0x0032, gdcm::VR::DS, dsList(*s.imagePosition));
    if (s.imageOrientation) putString(d, 0x0020, 0x0037, gdcm::VR::DS, dsList(*s.imageOrientation));
    putString(d, 0x0020, 0x0052, gdcm::VR::UI, s.frameOfReferenceUid);
    putUS(d, 0x0028, 0x0002, 1);
    putString(d, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    putUS(d, 0x0028, 0x0010, s.rows);
    putUS(d, 0x0028, 0x0011, s.columns);
    if (s.pixelSpacing) putString(d, 0x0028, 0x0030, gdcm::VR::DS, dsList(*s.pixelSpacing));
    putUS(d, 0x0028, 0x0100, s.bitsAllocated);
    putUS(d, 0x0028, 0x0101, s.bitsStored);
    putUS(d, 0x0028, 0x0102, s.highBit);
    putUS(d, 0x0028, 0x0103, s.pixelRepresentation);
    if (s.pixelPaddingValue) putUS(d, 0x0028, 0x0120, *s.pixelPaddingValue);
    if (s.rescaleIntercept) putString(d, 0x0028, 0x1052, gdcm::VR::DS, ds(*s.rescaleIntercept));
    if (s.rescaleSlope) putString(d, 0x0028, 0x1053, gdcm::VR::DS, ds(*s.rescaleSlope));
    if (s.rescaleSlope || s.rescaleIntercept) putString(d, 0x0028, 0x1054, gdcm::VR::LO, "HU");
    if (s.pixelData) {
        gdcm::DataElement px(gdcm::Tag(0x7fe0, 0x0010));
        px.SetVR(s.bitsAllocated > 8 ? gdcm::VR::OW : gdcm::VR::OB);
        std::vector<std::uint8_t> bytes = *s.pixelData;
        if (bytes.size() % 2) bytes.push_back(0);
        px.SetByteValue(reinterpret_cast<const char*>(bytes.data()), static_cast<std::uint32_t>(bytes.size()));
        d.Replace(px);
    }
    gdcm::FileMetaInformation& meta = f.GetHeader();
    meta.SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    // Serialised in memory and written by writeFileAtomic: GDCM asserts (aborts) when its file
    // stream fails mid-element, as on a full disk; a string stream fails only for lack of memory.
    std::ostringstream bytes;
    writer.SetStream(bytes);
    if (!writer.Write() || !bytes) throw FileError("cannot write " + file.string() + ": GDCM could not encode the slice");
    writeFileAtomic(file, bytes.view());
}

void writeDicomSeries(const fs::path& dir, const Volume& volume, const std::string& seriesDescription,
                      const std::string& patientPosition) {
    const Grid& g = volume.grid();
    if (volume.empty()) throw FileError("cannot write a DICOM series to " + dir.string() + ": the volume is empty");
    const std::string positionCode = dicomPatientPosition(patientPosition);
    if (!patientPosition.empty() && positionCode.empty())
        throw FileError("cannot write a DICOM series to " + dir.string() + ": '" + patientPosition +
                        "' is not a patient position");
    if (!g.axisUniform(0) || !g.axisUniform(1))
        throw FileError("cannot write a DICOM series to " + dir.string() +
                        ": DICOM slices need uniform in-plane spacing (this volume is rectilinear in x or y)");
    if (g.dim(0) > 65535 || g.dim(1) > 65535)
        throw FileError("cannot write a DICOM series to " + dir.string() + ": slices larger than 65535 pixels");
    // Into a fresh folder beside dir, renamed to dir when every slice is written.
    OutputTransaction output;
    const fs::path staged = output.stageFolder(dir);
    DicomSliceSpec s;
    s.studyUid = newDicomUid();
    s.seriesUid = newDicomUid();
    s.frameOfReferenceUid = newDicomUid();
    s.seriesDescription = seriesDescription;
    if (!positionCode.empty()) s.patientPosition = positionCode;
    s.rows = g.dim(1);
    s.columns = g.dim(0);
    s.pixelSpacing = std::array<double, 2>{g.spacing(1), g.spacing(0)};
    const glm::dmat3& m = g.direction();
    s.imageOrientation = std::array<double, 6>{m[0].x, m[0].y, m[0].z, m[1].x, m[1].y, m[1].z};
    s.rescaleIntercept = 0.0;
    s.rescaleSlope = 1.0;
    // Readers sort slices along row x column (DICOM's normal); when the volume's third axis
    // points the other way its slices read back in reverse order, with the same world geometry.
    const std::size_t sliceVoxels = static_cast<std::size_t>(g.dim(0)) * static_cast<std::size_t>(g.dim(1));
    std::vector<std::uint8_t> bytes(sliceVoxels * 2);
    output.write([&] {
        for (int k = 0; k < g.dim(2); ++k) {
            const glm::dvec3 ipp = g.indexToWorld({0.0, 0.0, static_cast<double>(k)});
            s.imagePosition = std::array<double, 3>{ipp.x, ipp.y, ipp.z};
            s.sliceThickness = g.voxelWidthAt({0.0, 0.0, static_cast<double>(k)});
            s.instanceNumber = k + 1;
            s.sopInstanceUid.clear();
            std::memcpy(bytes.data(), volume.data() + static_cast<std::size_t>(k) * sliceVoxels, bytes.size());
            s.pixelData = bytes;
            char name[32];
            std::snprintf(name, sizeof name, "slice%05d.dcm", k + 1);
            writeDicomSlice(staged / name, s);
        }
    });
}

} // namespace vcnav::io
