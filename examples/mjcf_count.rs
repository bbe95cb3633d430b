//! Instruction counts of reading an MJCF against parsing its XML, for callgrind (deterministic
//! where criterion's times are not on a loaded machine): `mjcf_count parse|read FILE.xml [N]`.
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::Path::new(&args[2]);
    let text = std::fs::read_to_string(path).unwrap();
    let n: usize = args.get(3).map_or(1000, |s| s.parse().unwrap());
    let mut k = 0;
    for _ in 0..n {
        k += match args[1].as_str() {
            "parse" => roxmltree::Document::parse(&text).unwrap().root().children().count(),
            _ => idim::model::mjcf::model_from_mjcf_str(&text, path.parent().unwrap()).unwrap().dof(),
        };
    }
    println!("{k}");
}
