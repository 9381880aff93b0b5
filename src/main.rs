fn main() {
    println!("traco-sumo");
}
