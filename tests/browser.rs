//! Issue 16 item 5 (the browser check): `report.html` of a run and of a study opened in a real
//! headless Chromium, driven through the DevTools protocol (headless_chrome). No console error
//! or uncaught exception; every `img` loaded (`complete && naturalWidth > 0`), one per figure
//! of `report.json`; every figure's box (and its image's) on the page, and a screenshot of the
//! image not blank (and, drawn at its own size, the file's pixels); every table under a
//! `(NAME.parquet)` heading (the summary and exceedance tables of a study) holds the cells of
//! `NAME.parquet`, floats to 6 significant digits, compared as text.
//!
//! The browser is the one headless_chrome finds (`CHROME`, else `chromium`, `google-chrome`, …
//! on `PATH`; `.ci/run` installs Debian's `chromium`). Where none starts, the test prints why
//! and passes, unless `CI` is set.

mod common;

use arrow::datatypes::DataType;
use common::drumdrive_ok;
use common::figures::{short_run, small_study, variance, FIXED};
use drumdrive::output::parquet::read_table;
use drumdrive::report::html::sig6;
use headless_chrome::browser::tab::Tab;
use headless_chrome::protocol::cdp::types::Event;
use headless_chrome::protocol::cdp::{Log, Page, Runtime};
use headless_chrome::{Browser, LaunchOptions};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A headless Chromium, or why none started. Without the sandbox: as root (CI containers)
/// Chromium refuses to start with it, and the pages opened are the test's own files.
fn launch() -> Result<Browser, String> {
    let options = LaunchOptions::default_builder()
        .headless(true)
        .sandbox(false)
        .window_size(Some((1400, 1000)))
        // The reports are built after the launch; the connection must outlive that wait.
        .idle_browser_timeout(Duration::from_secs(1800))
        .build()
        .map_err(|e| e.to_string())?;
    let browser = Browser::new(options).map_err(|e| format!("headless Chromium did not start: {e:#}"))?;
    let version = browser.get_version().map_err(|e| format!("{e:#}"))?;
    eprintln!("browser: {} ({})", version.product, version.user_agent);
    Ok(browser)
}

/// What the page logged as an error, as text: `Log.entryAdded` at level error (a resource
/// that failed to load, among others), `console.error`/`console.assert`, uncaught exceptions.
type Errors = Arc<Mutex<Vec<String>>>;

/// A new tab that records the errors of the pages it opens into the returned list.
fn tab_with_error_log(browser: &Browser) -> (Arc<Tab>, Errors) {
    let tab = browser.new_tab().unwrap();
    tab.set_default_timeout(Duration::from_secs(60));
    let errors: Errors = Arc::default();
    let sink = Arc::clone(&errors);
    tab.add_event_listener(Arc::new(move |event: &Event| {
        let line = match event {
            Event::LogEntryAdded(e) if e.params.entry.level == Log::LogEntryLevel::Error => Some(format!(
                "log ({:?}): {} {}",
                e.params.entry.source,
                e.params.entry.text,
                e.params.entry.url.clone().unwrap_or_default()
            )),
            Event::RuntimeConsoleAPICalled(e)
                if matches!(
                    e.params.Type,
                    Runtime::ConsoleAPICalledEventTypeOption::Error | Runtime::ConsoleAPICalledEventTypeOption::Assert
                ) =>
            {
                let args: Vec<String> = e
                    .params
                    .args
                    .iter()
                    .map(|a| match &a.value {
                        Some(serde_json::Value::String(s)) => s.clone(),
                        Some(v) => v.to_string(),
                        None => a.description.clone().unwrap_or_default(),
                    })
                    .collect();
                Some(format!("console.{:?}: {}", e.params.Type, args.join(" ")))
            }
            Event::RuntimeExceptionThrown(e) => Some(format!(
                "uncaught exception: {} {}",
                e.params.exception_details.text,
                e.params
                    .exception_details
                    .exception
                    .as_ref()
                    .and_then(|x| x.description.clone())
                    .unwrap_or_default()
            )),
            _ => None,
        };
        if let Some(line) = line {
            sink.lock().unwrap().push(line);
        }
    }))
    .unwrap();
    tab.enable_log().unwrap().enable_runtime().unwrap();
    (tab, errors)
}

/// `expression` evaluated in the page (awaited if a promise), which must give a string: JSON
/// (the expressions below end in `JSON.stringify`), parsed.
fn eval_json(tab: &Tab, expression: &str) -> serde_json::Value {
    let result = tab.evaluate(expression, true).unwrap();
    let text = match result.value {
        Some(serde_json::Value::String(s)) => s,
        other => panic!("{expression}: gave {other:?} ({:?})", result.description),
    };
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{expression}: {e}: {text}"))
}

/// Waits until every `img` has loaded or failed, then each one's `src`, `complete` and
/// `naturalWidth`/`naturalHeight`.
const IMAGES: &str = r#"Promise.all([...document.images].map(i => i.complete ? null :
    new Promise(r => { i.addEventListener('load', r); i.addEventListener('error', r); })))
  .then(() => JSON.stringify([...document.images].map(i => ({
    src: i.getAttribute('src'), complete: i.complete, w: i.naturalWidth, h: i.naturalHeight }))))"#;

/// Every `figure`: its image's `src`, its box and its image's box in document coordinates,
/// and the document's size.
const FIGURES: &str = r#"JSON.stringify((() => {
  const doc = document.documentElement;
  const page = r => ({ x: r.left + window.scrollX, y: r.top + window.scrollY, w: r.width, h: r.height });
  return [...document.querySelectorAll('figure')].map(f => {
    const img = f.querySelector('img');
    return { src: img && img.getAttribute('src'),
             figure: page(f.getBoundingClientRect()), img: img && page(img.getBoundingClientRect()),
             doc_w: Math.max(doc.scrollWidth, document.body.scrollWidth),
             doc_h: Math.max(doc.scrollHeight, document.body.scrollHeight) };
  });
})())"#;

/// The image of figure `i` scrolled into view: its content box (inside the border) in
/// document coordinates, `[x, y, w, h]`.
fn scrolled_image_box(tab: &Tab, i: usize) -> [f64; 4] {
    let js = format!(
        "JSON.stringify((() => {{ const img = document.querySelectorAll('figure')[{i}].querySelector('img'); \
         img.scrollIntoView({{block: 'start'}}); const r = img.getBoundingClientRect(); \
         return [r.left + img.clientLeft + window.scrollX, r.top + img.clientTop + window.scrollY, \
                 img.clientWidth, img.clientHeight]; }})())"
    );
    let b = eval_json(tab, &js);
    let b: Vec<f64> = b.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    [b[0], b[1], b[2], b[3]]
}

/// Every table right after an `h2` that ends in `(NAME.parquet)`: the file, the header cells
/// and the body rows' cells, as the page's text.
const TABLES: &str = r#"JSON.stringify([...document.querySelectorAll('h2')].flatMap(h => {
  const m = h.textContent.match(/\(([\w.-]+\.parquet)\)\s*$/);
  const t = h.nextElementSibling;
  if (!m || !t || t.tagName !== 'TABLE') return [];
  const rows = [...t.rows];
  const head = rows.length ? [...rows[0].cells].filter(c => c.tagName === 'TH').map(c => c.textContent) : [];
  return [{ file: m[1], head,
            body: rows.slice(1).map(r => [...r.cells].map(c => c.textContent)) }];
}))"#;

/// The probes of the error listener (see [`check_in_browser`]).
const PROBES: &str = r#"console.error('drumdrive-probe-console');
  const probe = new Image(); probe.src = 'drumdrive-probe-missing.png';
  setTimeout(() => { throw new Error('drumdrive-probe-exception'); }, 0);"#;

/// A PNG screenshot of the page's region `(x, y, w, h)` (CSS px, document coordinates; in the
/// viewport): its width, height and the grey level (0–255) of every pixel.
fn screenshot_grey(tab: &Tab, (x, y, w, h): (f64, f64, f64, f64)) -> (u32, u32, Vec<f64>) {
    let clip = Page::Viewport {
        x,
        y,
        width: w,
        height: h,
        scale: 1.0,
    };
    let bytes = tab
        .capture_screenshot(Page::CaptureScreenshotFormatOption::Png, None, Some(clip), true)
        .unwrap();
    png_grey(&bytes)
}

/// A PNG's width, height and the grey level (0–255) of every pixel.
fn png_grey(bytes: &[u8]) -> (u32, u32, Vec<f64>) {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    buffer.truncate(info.buffer_size());
    let grey = match info.color_type {
        png::ColorType::Rgb => buffer
            .chunks(3)
            .map(|p| p.iter().map(|&v| v as f64).sum::<f64>() / 3.0)
            .collect(),
        png::ColorType::Rgba => buffer
            .chunks(4)
            .map(|p| p[..3].iter().map(|&v| v as f64).sum::<f64>() / 3.0)
            .collect(),
        png::ColorType::Grayscale => buffer.iter().map(|&v| v as f64).collect(),
        png::ColorType::GrayscaleAlpha => buffer.chunks(2).map(|p| p[0] as f64).collect(),
        other => panic!("a PNG in {other:?}"),
    };
    (info.width, info.height, grey)
}

/// The cells of column `name` of `t` as `report.html` writes them: floats to 6 significant
/// digits ([`sig6`]), integers in full, text as is, nulls (and other types) empty; with the
/// float values, to check the rounding too.
fn expected_column(t: &drumdrive::output::parquet::ReadTable, name: &str) -> (Vec<String>, Option<Vec<Option<f64>>>) {
    match t.data_type(name).unwrap() {
        DataType::Float64 => {
            let v = t.opt_f64_column(name).unwrap();
            (v.iter().map(|x| x.map_or(String::new(), sig6)).collect(), Some(v))
        }
        DataType::Int64 => (
            t.opt_i64_column(name)
                .unwrap()
                .iter()
                .map(|x| x.map_or(String::new(), |x| x.to_string()))
                .collect(),
            None,
        ),
        DataType::Utf8 => (
            t.opt_utf8_column(name)
                .unwrap()
                .into_iter()
                .map(Option::unwrap_or_default)
                .collect(),
            None,
        ),
        DataType::Boolean => (t.bool_column(name).unwrap().iter().map(bool::to_string).collect(), None),
        _ => (vec![String::new(); t.num_rows()], None),
    }
}

/// Opens `dir/report.html` in a new tab of `browser` and checks it (see the module comment).
/// Returns the Parquet files whose tables were compared, the number of cells, of which floats.
fn check_in_browser(browser: &Browser, dir: &str) -> (Vec<String>, usize, usize) {
    let started = Instant::now();
    let page = Path::new(dir).join("report.html").canonicalize().unwrap();
    let url = format!("file://{}", page.display());
    let (tab, errors) = tab_with_error_log(browser);
    tab.navigate_to(&url).unwrap().wait_until_navigated().unwrap();
    assert_eq!(tab.get_url(), url, "the tab is not on the report");

    // The images: as many as report.json lists, each loaded with its size.
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(Path::new(dir).join("report.json")).unwrap()).unwrap();
    let listed: Vec<&str> = manifest["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["file"].as_str().unwrap())
        .collect();
    let images = eval_json(&tab, IMAGES);
    let images = images.as_array().unwrap();
    assert!(!images.is_empty(), "{dir}: no img on the page");
    let srcs: Vec<&str> = images.iter().map(|i| i["src"].as_str().unwrap()).collect();
    assert_eq!(srcs, listed, "{dir}: the page's images against report.json");
    for i in images {
        assert!(
            i["complete"] == true && i["w"].as_f64().unwrap() > 0.0 && i["h"].as_f64().unwrap() > 0.0,
            "{dir}: image not loaded: {i}"
        );
    }

    // The figures: each box, and its image's, on the page; the image on screen not blank.
    let figures = eval_json(&tab, FIGURES);
    let figures = figures.as_array().unwrap();
    assert_eq!(figures.len(), images.len(), "{dir}: a figure per image");
    for f in figures {
        let on_page = |what: &str| {
            let n = |k: &str| {
                f[what][k]
                    .as_f64()
                    .unwrap_or_else(|| panic!("{dir}: no {what} {k} in {f}"))
            };
            let (x, y, w, h) = (n("x"), n("y"), n("w"), n("h"));
            let (doc_w, doc_h) = (f["doc_w"].as_f64().unwrap(), f["doc_h"].as_f64().unwrap());
            assert!(w > 0.0 && h > 0.0, "{dir}: empty {what} box {f}");
            assert!(
                x >= 0.0 && y >= 0.0 && x + w <= doc_w + 0.5 && y + h <= doc_h + 0.5,
                "{dir}: {what} box off the page {f}"
            );
        };
        on_page("figure");
        on_page("img");
    }
    let mut same_size = 0;
    for (i, f) in figures.iter().enumerate() {
        let src = f["src"].as_str().unwrap();
        let [x, y, w, h] = scrolled_image_box(&tab, i);
        let (sw, sh, grey) = screenshot_grey(&tab, (x, y, w, h));
        assert!(
            (sw as f64 - w).abs() <= 1.0 && (sh as f64 - h).abs() <= 1.0,
            "{dir}: {src}: a screenshot of {sw}×{sh} of a {w}×{h} box"
        );
        let v = variance(&grey);
        assert!(
            v > 100.0,
            "{dir}: {src}: the figure on screen is blank (grey variance {v})"
        );
        // Drawn at its own size (1200 px wide here), the screenshot is the file's pixels.
        let (fw, fh, file) = png_grey(&std::fs::read(Path::new(dir).join(src)).unwrap());
        if (fw, fh) == (sw, sh) {
            let diff = grey.iter().zip(&file).map(|(a, b)| (a - b).abs()).sum::<f64>() / grey.len() as f64;
            assert!(
                diff <= 2.0,
                "{dir}: {src}: on screen it differs from the file by {diff} grey levels per pixel"
            );
            same_size += 1;
        }
    }

    // The tables of the Parquet files, header by header and cell by cell.
    let tables = eval_json(&tab, TABLES);
    let (mut files, mut cells, mut floats) = (Vec::new(), 0, 0);
    for table in tables.as_array().unwrap() {
        let file = table["file"].as_str().unwrap();
        files.push(file.to_owned());
        let t = read_table(&Path::new(dir).join(file)).unwrap();
        let names = t.column_names();
        let head: Vec<&str> = table["head"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        assert_eq!(head, names, "{dir}: the header of {file}");
        let body: Vec<Vec<&str>> = table["body"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect())
            .collect();
        assert_eq!(body.len(), t.num_rows(), "{dir}: the rows of {file}");
        for (col, name) in names.iter().enumerate() {
            let (want, values) = expected_column(&t, name);
            for (row, cells_of_row) in body.iter().enumerate() {
                assert_eq!(cells_of_row.len(), names.len(), "{dir}: {file} row {row}");
                let seen = cells_of_row[col];
                assert_eq!(seen, want[row], "{dir}: {file} row {row} column {name}");
                cells += 1;
                if let Some(v) = values.as_ref().and_then(|v| v[row]).filter(|v| !v.is_nan()) {
                    // The text is the value to 6 significant digits: within half a unit of
                    // the 6th digit.
                    let back: f64 = seen.parse().unwrap_or_else(|e| panic!("{file} {name}: {seen:?}: {e}"));
                    assert!(
                        back == v || (back - v).abs() <= 5.0000001e-6 * v.abs(),
                        "{dir}: {file} row {row} column {name}: {seen} for {v:e}"
                    );
                    floats += 1;
                }
            }
        }
    }

    // Three probes, one through each channel the listener hears: a console.error, an image
    // that is not there (Log, network) and an uncaught exception. Once all three are heard,
    // every error of the page before them was too (events arrive in order).
    tab.evaluate(PROBES, false).unwrap();
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let heard = errors.lock().unwrap().clone();
        let probes = [
            "console.Error: drumdrive-probe-console",
            "drumdrive-probe-missing.png",
            "drumdrive-probe-exception",
        ];
        if probes.iter().all(|p| heard.iter().any(|e| e.contains(p))) {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "{dir}: the listener did not hear the probes {probes:?}: {heard:#?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let errors: Vec<String> = errors
        .lock()
        .unwrap()
        .iter()
        .filter(|e| !e.contains("drumdrive-probe"))
        .cloned()
        .collect();
    assert!(errors.is_empty(), "{dir}: errors in the browser: {errors:#?}");
    tab.close(false).unwrap();
    eprintln!(
        "{dir}: {} images, {} figures ({same_size} on screen at their size, pixel for pixel), \
         {cells} table cells ({floats} floats) checked in {:.1} s",
        images.len(),
        figures.len(),
        started.elapsed().as_secs_f64()
    );
    (files, cells, floats)
}

#[test]
fn the_reports_of_a_run_and_a_study_show_in_headless_chromium() {
    let browser = match launch() {
        Ok(b) => b,
        Err(why) if std::env::var_os("CI").is_some() => panic!("CI is set and {why}"),
        Err(why) => {
            eprintln!("skipped: {why} (install Chromium, e.g. Debian's `chromium`, or set CHROME)");
            return;
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let (run, study) = std::thread::scope(|s| {
        let run = s.spawn(|| short_run(dir.path(), "a", ("", "")));
        let study = s.spawn(|| small_study(dir.path(), "s", FIXED));
        (run.join().unwrap(), study.join().unwrap())
    });
    drumdrive_ok(&["report", &run]);
    drumdrive_ok(&["report", &study]);
    check_in_browser(&browser, &run);
    let (files, cells, floats) = check_in_browser(&browser, &study);
    for want in ["summary.parquet", "exceedance.parquet"] {
        assert!(
            files.iter().any(|f| f == want),
            "the study's page has no table of {want}: {files:?}"
        );
    }
    assert!(
        cells > 0 && floats > 0,
        "the study's page: {cells} cells, {floats} floats"
    );
}
