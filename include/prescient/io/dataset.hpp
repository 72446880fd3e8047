// io/dataset.hpp: datasets of labelled motions, loaded from folders in any of the supported layouts.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "prescient/core/trajectory.hpp"

namespace prescient::io {

// the file layouts a dataset folder can hold
enum class DatasetFormat {
  kAuto,   // detect from the files present
  kXsens,  // Xsens MVN exports: pN.csv (161 columns) [+ N.csv], no header, rate given by the user
  kPaper,  // the paper's published robot layout: N.csv (32 iCub joints), pN.csv (waist z, right hand xyz,
           // left hand xyz), cN.csv (centre of mass xyz); no header; 100 Hz
  kCsv,    // plain "time,<name>,..." files, any names
};

// options for load_dataset
struct LoadOptions {
  DatasetFormat format = DatasetFormat::kAuto;
  double rate_hz = 0.0;  // sampling rate of headerless layouts; 0 = the layout's default (Xsens 60, paper 100)
  std::string task;      // task label of every motion; empty = the index's label, else the folder name
};

// the signals prescient predicts for a layout:
//   Xsens: right_hand_x/y/z, left_hand_x/y/z [m] (RightHand/LeftHand segment positions), waist_z [m] (Pelvis z)
//   paper: waist_z, right_hand_x/y/z, left_hand_x/y/z [m], com_x/y/z [m], then the 32 iCub joints [rad]
//   csv: every column of the file
// loads every motion of one task folder. Recordings are sorted by their numeric id. Throws core::InputError (file,
// line, column) on the first malformed file; nothing partial is returned.
std::vector<core::Motion> load_task_folder(const std::filesystem::path& folder, const LoadOptions& options = {});

// one recording file: a 'time,...' CSV, an Xsens pN.csv or a paper pN.csv (with its N.csv and cN.csv); the prediction
// signals of load_task_folder, the other files of its folder unread. Throws core::InputError naming the file.
core::Trajectory load_recording(const std::filesystem::path& path, const LoadOptions& options = {});

// loads a dataset: either a task folder itself (it holds .csv files), or a folder whose subfolders are task folders
// (subfolders without .csv files and hidden ones are skipped), or an index file (a folder's "index.csv", or any file
// given directly) with rows "task,path", an optional "task,path" header and paths relative to the index. Motions of
// all tasks, tasks sorted by name (stable). Any malformed file fails the whole load.
std::vector<core::Motion> load_dataset(const std::filesystem::path& path, const LoadOptions& options = {});

// the detected layout of a folder (kAuto never returned), from the first line of its files: a pN.csv starting with
// "time," means kCsv; one with 161 cells kXsens; one with 7 cells kPaper (its N.csv must have 32 cells and cN.csv 3);
// otherwise kCsv when a .csv file starts with "time,". Throws core::InputError when no known layout matches.
DatasetFormat detect_format(const std::filesystem::path& folder);

// the names of the iCub joints of the paper's N.csv files, in column order (the public iCub model's joint order)
const std::vector<std::string>& paper_joint_names();

}  // namespace prescient::io
